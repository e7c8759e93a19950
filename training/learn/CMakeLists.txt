# hbeo-train: VBPCA shape subspace, libtorch network, .hbw export. Host only.
find_package(Torch REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(CLI11 REQUIRED)
# Torch's imported targets are directory-scoped; tests/ links this library
# from another directory, so make them visible there.
get_directory_property(_hbeo_learn_imported IMPORTED_TARGETS)
foreach(t IN LISTS _hbeo_learn_imported)
  get_target_property(_g ${t} IMPORTED_GLOBAL)
  if(NOT _g)
    set_target_properties(${t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()

add_library(hbeo_training_learn STATIC
  vbpca.cpp
  subspace.cpp
  net.cpp
  fit.cpp
  fit_state.cpp
  fit_epoch.cpp
  mirror.cpp
  hbw.cpp
  import.cpp)
target_include_directories(hbeo_training_learn PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/training)
target_link_libraries(hbeo_training_learn PUBLIC hbeo::kernels Eigen3::Eigen ${TORCH_LIBRARIES})
# The dataset reader lives in training/data; link it when that library exists.
if(TARGET hbeo_training_data)
  target_link_libraries(hbeo_training_learn PUBLIC hbeo_training_data)
  target_compile_definitions(hbeo_training_learn PUBLIC HBEO_HAVE_TRAINING_DATA=1)
endif()
# The .hbw file is read and written only by codegen's weights library
# (codegen/weights_file.h); codegen/ is configured before training/.
target_link_libraries(hbeo_training_learn PUBLIC hbeo_codegen_lib)
target_compile_options(hbeo_training_learn PRIVATE -Wall -Wextra)

add_executable(hbeo-train main.cpp)
target_link_libraries(hbeo-train PRIVATE hbeo_training_learn CLI11::CLI11)
