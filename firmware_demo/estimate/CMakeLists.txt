# hbeo-estimate: one segmented depth image from any sensor (16-bit PNG, PFM,
# .npy; a mask or a box; ROS camera_info) -> class and orientation, with the
# runtime and the default model linked statically (docs/quickstart.md). x86-64
# / native host tool; needs stb (libstb-dev, header-only). hbeo_estimate_io:
# the file formats, shared with tests/estimate. hbeo-make-estimate-samples
# writes samples/ with the project's own raycaster and procedural shapes.
if(CMAKE_CROSSCOMPILING OR NOT TARGET hbeo_model_default OR NOT TARGET hbeo_codegen_lib)
  return()
endif()
find_path(HBEO_STB_INCLUDE_DIR stb/stb_image.h)
if(NOT HBEO_STB_INCLUDE_DIR)
  message(STATUS "hbeo: stb (libstb-dev) not found, hbeo-estimate skipped")
  return()
endif()

add_library(hbeo_estimate_io STATIC io.cpp)
target_include_directories(hbeo_estimate_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HBEO_STB_INCLUDE_DIR})
target_compile_options(hbeo_estimate_io PRIVATE -Wall -Wextra)

add_executable(hbeo-estimate main.cpp picture.cpp)
target_link_libraries(hbeo-estimate PRIVATE hbeo_estimate_io hbeo_codegen_lib hbeo_runtime hbeo_model_default)
target_compile_options(hbeo-estimate PRIVATE -Wall -Wextra)
# Next to hbeo-firmware-demo: build/demo/firmware_demo/hbeo-estimate.
set_target_properties(hbeo-estimate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/..)

add_executable(hbeo-make-estimate-samples make_samples.cpp)
target_link_libraries(hbeo-make-estimate-samples PRIVATE hbeo_estimate_io hbeo_runtime)
target_compile_options(hbeo-make-estimate-samples PRIVATE -ffp-contract=off -Wall -Wextra)
