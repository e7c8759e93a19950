# hbeo::kernels_xnnpack — the optional XNNPACK backend for conv2d / fc. A
# separate library so that hbeo::kernels never depends on XNNPACK; it is a
# speed backend held to a tolerance, never the golden path (DESIGN.md).
add_library(hbeo_kernels_xnnpack STATIC src/xnn_backend.cpp)
add_library(hbeo::kernels_xnnpack ALIAS hbeo_kernels_xnnpack)
set_target_properties(hbeo_kernels_xnnpack PROPERTIES
  EXPORT_NAME kernels_xnnpack OUTPUT_NAME hbeo_kernels_xnnpack)
target_include_directories(hbeo_kernels_xnnpack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(hbeo_kernels_xnnpack PRIVATE ${HBEO_TARGET_FLAGS}
  $<$<COMPILE_LANGUAGE:CXX>:${HBEO_TARGET_CXX_FLAGS}>)
# The imported XNNPACK target is not part of the export set: installed
# consumers get the library files by path instead.
target_link_libraries(hbeo_kernels_xnnpack
  PUBLIC hbeo_kernels
         $<BUILD_INTERFACE:hbeo_xnnpack_imported>
         $<INSTALL_INTERFACE:${XNNPACK_LIBRARY};${PTHREADPOOL_LIBRARY}>)

install(TARGETS hbeo_kernels_xnnpack EXPORT hbeoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hbeo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
