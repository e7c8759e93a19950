# hbeo_codegen_lib: reader and writer of the weights file (docs/weights-format.md),
# shared by hbeo-codegen, the trainer's export and the tests; plus the source
# generator and the random default model. Host tool: links the runtime only to
# compute the arena size with the runtime's own planner.
add_library(hbeo_codegen_lib STATIC weights_file.cpp codegen.cpp)
target_include_directories(hbeo_codegen_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(hbeo_codegen_lib PUBLIC cxx_std_17)
# -ffp-contract=off: the random model must come out the same on every host.
target_compile_options(hbeo_codegen_lib PRIVATE -Wall -Wextra -ffp-contract=off)
target_link_libraries(hbeo_codegen_lib PUBLIC hbeo_runtime)

add_executable(hbeo-codegen main.cpp)
target_link_libraries(hbeo-codegen PRIVATE hbeo_codegen_lib)
target_compile_options(hbeo-codegen PRIVATE -Wall -Wextra)

# Installed for controllers outside this tree: include(${hbeo_DIR}/HbeoModel.cmake)
# then hbeo_add_model() finds this tool on PATH or via HBEO_CODEGEN_EXECUTABLE.
install(TARGETS hbeo-codegen RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/cmake/HbeoModel.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hbeo)
