// A library of exemplar shapes: occupancy grids of real objects in the
// model's canonical frame, one class each; a model may carry one
// (ModelDesc::library) and a caller may set its own
// (Estimator::set_shape_library), e.g. the CAD models of the objects a robot
// handles. The estimator then picks the exemplar that best explains the view
// and raycasts it instead of the decoded shape (Options::retrieval_candidates;
// docs/runtime.md, "Shape retrieval").
#pragma once
#include <cstdint>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"
#include "hbeo/model.h"

namespace hbeo {

struct ShapeLibrary {
  int grid = 0;                      // edge; must be the model's grid
  int count = 0;                     // exemplars, >= 1
  const uint8_t* classes = nullptr;  // [count]: the model's class index of each
  // [count][shape_library_bytes(grid)]: voxel v = (z*g + y)*g + x of an
  // exemplar is bit v % 8 of its byte v / 8 (x fastest, as
  // kernels::voxel_grid_build_u8 reads a byte grid; bytes, so the layout
  // does not depend on the target's endianness).
  const uint8_t* bits = nullptr;
};

constexpr int shape_library_bytes(int g) { return (g * g * g + 7) / 8; }

// kOk, or kInvalidArgument with a static reason: a null pointer, a grid that
// is not the model's, no exemplar, a class index out of the model's range.
Status validate_shape_library(const ShapeLibrary* lib, const ModelDesc& m, const char** why);

// The (up to) max_n (at most kMaxRetrievalCandidates) exemplars of class cls
// with the highest IoU with shape,
// best first (the lower index on ties), none with an IoU of 0: their indices
// in idx[] and IoUs in iou[] (may be null); returns how many.
int rank_exemplars(const ShapeLibrary& lib, const kernels::VoxelGrid& shape, int cls, int max_n, int* idx,
                   float* iou);

// Exemplar index's voxels as a raycaster grid.
Status exemplar_grid(const ShapeLibrary& lib, int index, kernels::VoxelGrid* out);

// Packs a byte grid (occ[v] != 0: occupied) into the library's bit layout;
// out has shape_library_bytes(g) bytes. For tools that build a library.
void shape_library_pack(const uint8_t* occ, int g, uint8_t* out);

}  // namespace hbeo
