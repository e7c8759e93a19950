# libFuzzer targets (HBEO_BUILD_FUZZ, clang only; scripts/fuzz builds and runs
# them). The whole build is instrumented (top-level CMakeLists.txt); these link
# libFuzzer's main. Seed corpora: corpus/<target>/.
set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
function(hbeo_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                             ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_options(${name} PRIVATE ${_fuzz_flags} -ffp-contract=off)
  target_link_options(${name} PRIVATE ${_fuzz_flags})
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

hbeo_fuzz_target(adapter_fuzz hbeo::kernels hbeo::runtime)
if(TARGET hbeo_model_default)
  hbeo_fuzz_target(estimator_fuzz hbeo::runtime hbeo_model_default)
endif()
# The weights parser and the code emitter (written alongside codegen).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/weights_fuzz.cpp AND TARGET hbeo_codegen_lib)
  hbeo_fuzz_target(weights_fuzz hbeo_codegen_lib)
endif()
