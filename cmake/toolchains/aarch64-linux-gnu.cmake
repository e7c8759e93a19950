# Cross build for aarch64 Linux; tests run under qemu-aarch64 through ctest.
# The XNNPACK sysroot comes from scripts/bootstrap (.deps/arm64-sysroot).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

get_filename_component(_hbeo_root "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(HBEO_ARM64_SYSROOT "${_hbeo_root}/.deps/arm64-sysroot" CACHE PATH "arm64 package sysroot")

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu ${HBEO_ARM64_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "-Wl,-rpath-link,${HBEO_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu")
set(CMAKE_CROSSCOMPILING_EMULATOR
    qemu-aarch64;-L;/usr/aarch64-linux-gnu;-E;LD_LIBRARY_PATH=${HBEO_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu)
# Header-only packages live on the host.
set(Catch2_DIR /usr/lib/cmake/Catch2 CACHE PATH "")
set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "")
