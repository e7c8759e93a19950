# bench_runtime needs the generated default model and the sample frames.
if(TARGET hbeo_model_default)
  find_package(Threads REQUIRED)  # the parallel-steps entries' thread pool
  target_link_libraries(bench_${stem} PRIVATE hbeo_model_default Threads::Threads)
  target_compile_definitions(bench_${stem} PRIVATE
    HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
  target_include_directories(bench_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_demo)
endif()
