# Firmware demo: a controller-style program statically linked with
# hbeo::runtime and the generated default model; runs the committed sample
# frames under a step budget (scripts/demo). hbeo-make-frames regenerates the
# frames from procedural shapes.
if(NOT TARGET hbeo_model_default)
  return()
endif()
add_executable(hbeo-firmware-demo main.cpp)
target_link_libraries(hbeo-firmware-demo PRIVATE hbeo_runtime hbeo_model_default)
target_compile_options(hbeo-firmware-demo PRIVATE ${HBEO_TARGET_FLAGS}
  $<$<COMPILE_LANGUAGE:CXX>:${HBEO_TARGET_CXX_FLAGS}>)
target_compile_definitions(hbeo-firmware-demo PRIVATE
  HBEO_DEMO_FRAMES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/frames")

# hbeo-arena-plan: the default model's arena plan as a table (docs/runtime.md).
add_executable(hbeo-arena-plan arena_plan.cpp)
target_link_libraries(hbeo-arena-plan PRIVATE hbeo_runtime hbeo_model_default)

add_executable(hbeo-make-frames make_frames.cpp)
target_link_libraries(hbeo-make-frames PRIVATE hbeo_runtime)  # frame.h: hbeo::View
target_compile_options(hbeo-make-frames PRIVATE -ffp-contract=off)
add_subdirectory(estimate)  # hbeo-estimate: your own depth image (docs/quickstart.md)
