# hbeo-data: fetch packages, load meshes, voxelize, render views, write the
# dataset (dataset.h). Host only: exceptions, std containers, assimp, Embree,
# libzip and Eigen are fine here; nothing here is linked into runtime/.
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(libzip REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(Threads REQUIRED)

add_library(hbeo_training_data STATIC
  dataset.cpp mesh.cpp voxelize.cpp embree_scene.cpp render.cpp procedural.cpp manifest.cpp sensor.cpp torcs.cpp trigger.cpp
  pipeline.cpp build_dataset.cpp aspects.cpp build_jobs.cpp preview.cpp)
target_include_directories(hbeo_training_data PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hbeo_training_data PUBLIC hbeo::kernels
  PRIVATE assimp::assimp embree libzip::zip Eigen3::Eigen Threads::Threads)
# Same rounding on every build: no FMA contraction in the geometry code.
target_compile_options(hbeo_training_data PRIVATE -ffp-contract=off -Wall -Wextra)

add_executable(hbeo-data main.cpp)
target_link_libraries(hbeo-data PRIVATE hbeo_training_data)
target_compile_options(hbeo-data PRIVATE -ffp-contract=off -Wall -Wextra)
