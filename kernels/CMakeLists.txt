# hbeo::kernels — pure functions over caller-owned buffers. Depends on the
# C++ standard library only. Variants are picked by file name:
#   *__sse2.cpp, *__avx2.cpp : x86-64 only (avx2 files get -mavx2, never -mfma)
#   *__neon.cpp              : aarch64 only
#   anything else            : every build
file(GLOB_RECURSE HBEO_KERNEL_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
set(_kept)
foreach(src IN LISTS HBEO_KERNEL_SOURCES)
  if(src MATCHES "__(sse2|avx2)\\.cpp$")
    if(HBEO_ARCH STREQUAL "x86")
      list(APPEND _kept ${src})
      if(src MATCHES "__avx2\\.cpp$")
        set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "-mavx2")
      endif()
    endif()
  elseif(src MATCHES "__neon\\.cpp$")
    if(HBEO_ARCH STREQUAL "arm")
      list(APPEND _kept ${src})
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
