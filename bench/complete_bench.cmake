# bench_complete_bench needs the generated default model and the sample frames.
if(TARGET hbeo_model_default)
  target_link_libraries(bench_${stem} PRIVATE hbeo_model_default)
  target_compile_definitions(bench_${stem} PRIVATE
    HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
  target_include_directories(bench_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_demo)
endif()
