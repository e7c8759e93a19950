# bench_scaling_bench builds random models of other sizes (codegen) and runs
# them on the sample frames.
if(TARGET hbeo_codegen_lib)
  target_link_libraries(bench_${stem} PRIVATE hbeo_codegen_lib)
  target_compile_definitions(bench_${stem} PRIVATE
    HBEO_FRAMES_DIR="${PROJECT_SOURCE_DIR}/firmware_demo/frames")
  target_include_directories(bench_${stem} PRIVATE ${PROJECT_SOURCE_DIR}/firmware_demo
                                                   ${PROJECT_SOURCE_DIR}/codegen)
endif()
