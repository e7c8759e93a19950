# hbeo-eval: the paper's tables and figures through the runtime (docs/eval.md).
# Host only. hbeo_training_eval_lib holds the testable logic (statistics,
# angle extraction, sensor model, evaluation, reports).
find_package(embree 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_library(hbeo_training_eval_lib STATIC
  stats.cpp angles.cpp evaluate.cpp aggregate.cpp report.cpp results_md.cpp run.cpp
  symmetry.cpp library.cpp)
target_include_directories(hbeo_training_eval_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hbeo_training_eval_lib
  PUBLIC hbeo_training_data hbeo_codegen_lib hbeo::runtime hbeo::kernels
         nlohmann_json::nlohmann_json
  PRIVATE embree)
target_compile_options(hbeo_training_eval_lib PRIVATE -ffp-contract=off -Wall -Wextra)

add_executable(hbeo-eval main.cpp)
target_link_libraries(hbeo-eval PRIVATE hbeo_training_eval_lib CLI11::CLI11)
target_compile_options(hbeo-eval PRIVATE -Wall -Wextra)

add_executable(hbeo-library library_main.cpp)
target_link_libraries(hbeo-library PRIVATE hbeo_training_eval_lib CLI11::CLI11)
target_compile_options(hbeo-library PRIVATE -Wall -Wextra)
