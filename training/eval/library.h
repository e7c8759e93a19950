// A shape library (hbeo::ShapeLibrary, runtime/include/hbeo/shape_library.h)
// built from real meshes: each object voxelized into the model's grid with
// the data pipeline's voxelizer (as the training targets and the known-shape
// rows are), packed, and labelled with the model's index of its class.
// hbeo-eval --default-shape-library train builds one from the manifest's
// train split for the default rows (docs/runtime.md, "Shape retrieval").
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "evaluate.h"
#include "hbeo/shape_library.h"

namespace hbeo::eval {

struct OwnedShapeLibrary {
  std::vector<uint8_t> classes;
  std::vector<uint8_t> bits;
  std::vector<std::string> names;
  ShapeLibrary lib;  // points into the vectors above
};

// Objects whose class the model does not name, or whose voxelization fails
// or is empty, are left out (named in *skipped). False with a message when
// no exemplar is left.
bool build_shape_library(const std::vector<EvalObject>& objects, const ModelDesc& m, OwnedShapeLibrary* out,
                         std::vector<std::string>* skipped, std::string* error);

}  // namespace hbeo::eval
