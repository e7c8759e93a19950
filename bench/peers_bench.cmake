# bench_peers_bench: the same network in libtorch and OpenCV DNN beside the
# runtime's reference and XNNPACK backends, so the ratios come from one run.
if(TARGET hbeo_training_learn AND TARGET hbeo_codegen_lib AND TARGET hbeo_runtime)
  target_link_libraries(bench_${stem} PRIVATE hbeo_training_learn hbeo_codegen_lib hbeo::runtime)
  target_compile_definitions(bench_${stem} PRIVATE HBEO_PEERS_FULL=1
    HBEO_SOURCE_DIR_BENCH="${PROJECT_SOURCE_DIR}")
endif()
