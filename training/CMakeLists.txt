# Host-only offline pipeline. Never linked into runtime/ or kernels/.
#   data/  : hbeo-data  (fetch packages, load meshes, voxelize, render, dataset)
#   learn/ : hbeo-train (VBPCA subspace, libtorch network, weights export)
#   eval/  : hbeo-eval  (the paper's tables through the runtime)
foreach(sub data learn eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
