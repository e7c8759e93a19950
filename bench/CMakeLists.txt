# Google Benchmark programs, one per *_bench.cpp (bench_<stem>); one thread.
# scripts/bench runs them all and merges their JSON.
find_package(benchmark REQUIRED)
find_package(OpenCV 4 QUIET COMPONENTS core imgproc dnn)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src IN LISTS _benches)
  get_filename_component(stem ${src} NAME_WE)
  add_executable(bench_${stem} ${src})
  target_link_libraries(bench_${stem} PRIVATE hbeo::kernels benchmark::benchmark)
  # codegen/aligned.h: 64-byte aligned buffers, as the runtime's.
  target_include_directories(bench_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/codegen)
  if(OpenCV_FOUND)
    target_include_directories(bench_${stem} PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(bench_${stem} PRIVATE ${OpenCV_LIBS})
    target_compile_definitions(bench_${stem} PRIVATE HBEO_HAVE_OPENCV=1)
  endif()
  if(TARGET hbeo_kernels_xnnpack)
    target_link_libraries(bench_${stem} PRIVATE hbeo::kernels_xnnpack)
    target_compile_definitions(bench_${stem} PRIVATE HBEO_HAVE_XNNPACK=1)
  endif()
  if(TARGET hbeo_runtime)
    target_link_libraries(bench_${stem} PRIVATE hbeo::runtime)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stem}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${stem}.cmake)
  endif()
endforeach()

# hbeo-time-bounds: per-step median / worst case and deadline overshoot under
# load (docs/runtime.md, "Time bounds"); a plain program, not a benchmark
# (scripts/bench runs bench_* only).
if(TARGET hbeo_model_default)
  find_package(Threads REQUIRED)
  add_executable(hbeo-time-bounds time_bounds.cpp)
  target_link_libraries(hbeo-time-bounds PRIVATE hbeo::runtime hbeo_model_default Threads::Threads)
  target_include_directories(hbeo-time-bounds PRIVATE ${PROJECT_SOURCE_DIR}/firmware_demo)
  target_compile_definitions(hbeo-time-bounds PRIVATE
    HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
endif()
