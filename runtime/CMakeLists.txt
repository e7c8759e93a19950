# hbeo::runtime — the allocation-free anytime estimator over hbeo::kernels:
# model descriptor checks, arena planning, network executor, anytime loop.
# Target-path code: no heap after init, no exceptions, no RTTI, no libm.
set(_rt_sources
  src/model.cpp
  src/arena.cpp
  src/estimator.cpp
  src/proposal.cpp
  src/verifier.cpp
  src/refine.cpp
  src/shape_library.cpp
  src/renderer.cpp
  src/result_hash.cpp)
if(TARGET hbeo_kernels_xnnpack)
  list(APPEND _rt_sources src/xnn_net.cpp)
endif()

add_library(hbeo_runtime STATIC ${_rt_sources})
add_library(hbeo::runtime ALIAS hbeo_runtime)
set_target_properties(hbeo_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME hbeo_runtime)
target_include_directories(hbeo_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(hbeo_runtime PRIVATE ${HBEO_TARGET_FLAGS}
  $<$<COMPILE_LANGUAGE:CXX>:${HBEO_TARGET_CXX_FLAGS}>)
target_compile_features(hbeo_runtime PUBLIC cxx_std_17)
target_link_libraries(hbeo_runtime PUBLIC hbeo_kernels)
if(TARGET hbeo_kernels_xnnpack)
  target_link_libraries(hbeo_runtime PUBLIC hbeo_kernels_xnnpack)
  target_compile_definitions(hbeo_runtime PRIVATE HBEO_RUNTIME_XNNPACK=1)
endif()

install(TARGETS hbeo_runtime EXPORT hbeoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hbeo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
