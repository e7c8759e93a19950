cmake_minimum_required(VERSION 3.20)
project(hbeo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(HBEO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(HBEO_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(HBEO_WITH_XNNPACK "Build the XNNPACK network backend" ON)
option(HBEO_BUILD_TRAINING "Build the host-only training pipeline (libtorch, assimp, Embree)" OFF)
# Within the training pipeline, the libtorch trainer (training/learn, hbeo-train,
# and the tests and benches that need it); OFF keeps hbeo-data and hbeo-eval.
option(HBEO_BUILD_TRAINER "With HBEO_BUILD_TRAINING: also build the libtorch trainer" ON)
option(HBEO_WITH_OPENCV_TESTS "Build tests that compare against OpenCV" ON)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(HBEO_ARCH x86)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  set(HBEO_ARCH arm)
else()
  set(HBEO_ARCH generic)
endif()

# Determinism flags for everything on the target path (DESIGN.md): no FMA
# contraction, no errno-setting libm calls (so sqrt is one instruction), and
# no -ffast-math anywhere.
set(HBEO_TARGET_FLAGS -ffp-contract=off -fno-math-errno
    -Wall -Wextra)
set(HBEO_TARGET_CXX_FLAGS -fno-exceptions -fno-rtti)

# Checking builds (scripts/test --sanitize, scripts/fuzz), each in its own
# build folder. HBEO_SANITIZE: sanitizers for every target of the build, e.g.
# "address,undefined" (GCC or clang); UBSan reports abort. HBEO_BUILD_FUZZ:
# libFuzzer targets (tests/fuzz, clang only); every library is instrumented
# for coverage, ASan and UBSan. HBEO_WERROR: -Werror for the target-path
# libraries (kernels, runtime, XNNPACK backend).
set(HBEO_SANITIZE "" CACHE STRING "Sanitizers for the whole build, e.g. address,undefined")
option(HBEO_BUILD_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(HBEO_WERROR "Warnings are errors in kernels/ and runtime/" OFF)
if(HBEO_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HBEO_BUILD_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  if(NOT HBEO_SANITIZE)
    set(HBEO_SANITIZE "address,undefined")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(HBEO_SANITIZE)
  add_compile_options(-fsanitize=${HBEO_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${HBEO_SANITIZE} -fno-sanitize-recover=all)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HbeoDeps)

add_subdirectory(kernels)
add_subdirectory(runtime)
add_subdirectory(codegen)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/models/CMakeLists.txt)
  add_subdirectory(models)
endif()
add_subdirectory(firmware_demo)
if(HBEO_BUILD_TRAINING)
  add_subdirectory(training)
endif()
if(HBEO_WERROR)
  foreach(_t hbeo_kernels hbeo_runtime hbeo_kernels_xnnpack)
    if(TARGET ${_t})
      target_compile_options(${_t} PRIVATE -Werror)
    endif()
  endforeach()
endif()
if(HBEO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HBEO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installed package: find_package(hbeo) -> hbeo::kernels, hbeo::runtime.
install(EXPORT hbeoTargets NAMESPACE hbeo::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hbeo)
configure_package_config_file(cmake/hbeoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hbeoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hbeo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hbeoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hbeoConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/hbeoConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hbeo)
