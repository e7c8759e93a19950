# hbeo::kernels — pure functions over caller-owned buffers. Depends on the
# C++ standard library only. Variants are picked by file name, one row per
# ISA here (src/dispatch.cpp holds the matching row of kernels):
#   *__sse2.cpp, *__avx2.cpp, *__avx512.cpp : x86-64 only (avx2 files get
#                              -mavx2, avx512 files -mavx512f; never -mfma)
#   *__neon.cpp              : aarch64 only
#   anything else            : every build
set(_isa_arch_sse2 x86)
set(_isa_flags_sse2 "")
set(_isa_arch_avx2 x86)
set(_isa_flags_avx2 -mavx2)
set(_isa_arch_avx512 x86)
set(_isa_flags_avx512 -mavx512f)
set(_isa_arch_neon arm)
set(_isa_flags_neon "")

file(GLOB_RECURSE HBEO_KERNEL_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(_kept)
foreach(src IN LISTS HBEO_KERNEL_SOURCES)
  set(_isa "")
  if(src MATCHES "__([a-z0-9]+)\\.cpp$")
    set(_isa ${CMAKE_MATCH_1})
  endif()
  if(DEFINED _isa_arch_${_isa})
    if(HBEO_ARCH STREQUAL "${_isa_arch_${_isa}}")
      list(APPEND _kept ${src})
      if(NOT "${_isa_flags_${_isa}}" STREQUAL "")
        set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "${_isa_flags_${_isa}}")
      endif()
    endif()
  else()
    list(APPEND _kept ${src})
  endif()
endforeach()

add_library(hbeo_kernels STATIC ${_kept})
add_library(hbeo::kernels ALIAS hbeo_kernels)
set_target_properties(hbeo_kernels PROPERTIES EXPORT_NAME kernels OUTPUT_NAME hbeo_kernels)
target_include_directories(hbeo_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Private: "simd/<isa>.h", "sdf/sdf_internal.h" from any source file.
target_include_directories(hbeo_kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(hbeo_kernels PRIVATE ${HBEO_TARGET_FLAGS}
  $<$<COMPILE_LANGUAGE:CXX>:${HBEO_TARGET_CXX_FLAGS}>)
target_compile_definitions(hbeo_kernels PUBLIC
  $<$<STREQUAL:${HBEO_ARCH},x86>:HBEO_ARCH_X86=1>
  $<$<STREQUAL:${HBEO_ARCH},arm>:HBEO_ARCH_ARM=1>)
target_compile_features(hbeo_kernels PUBLIC cxx_std_17)

install(TARGETS hbeo_kernels EXPORT hbeoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hbeo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Optional XNNPACK backend: a separate library, so hbeo::kernels itself never
# links XNNPACK.
if(HBEO_HAVE_XNNPACK AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/xnnpack/CMakeLists.txt)
  add_subdirectory(xnnpack)
endif()
