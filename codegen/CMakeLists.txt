# hbeo_codegen_lib: reader and writer of the weights file (docs/weights-format.md),
# shared by hbeo-codegen, the trainer's export and the tests. Host only.
add_library(hbeo_codegen_lib STATIC weights_file.cpp)
target_include_directories(hbeo_codegen_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(hbeo_codegen_lib PUBLIC cxx_std_17)
target_compile_options(hbeo_codegen_lib PRIVATE -Wall -Wextra)
