// hbeo-codegen's library: weights file -> NAME_model.h / NAME_model.cpp
// (alignas(64) const arrays, a constexpr hbeo::ModelDesc, the exact arena
// size), a deterministic random model in the default network's format, and a
// heap-backed ModelDesc over a WeightsFile for host tools and tests.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hbeo/model.h"
#include "hbeo/shape_library.h"
#include "weights_file.h"

namespace hbeo::codegen {

struct Generated {
  std::string header;  // NAME_model.h
  std::string source;  // NAME_model.cpp
  std::size_t arena_bytes = 0;
};

// name: [a-z_][a-z0-9_]*, becomes namespace hbeo::models::NAME_model.
// source_label: shown in the banner (a file name, no directories, so the
// output does not depend on where the build runs).
bool generate_sources(const WeightsFile& wf, const std::string& name,
                      const std::string& source_label, Generated* out,
                      std::string* err);

struct RandomModelOptions {
  uint64_t seed = 1;
  bool mdn = true;
  std::vector<std::string> classes = {"car", "airplane", "sofa", "chair"};
  int input = 64;
  int grid = 32;
  int shape_dim = 64;
  int mdn_k = 5;
  // Conv channels and strides of the trunk (default network hbeo-cnn-v1).
  std::vector<int> conv_channels = {16, 32, 64, 128, 64};
  std::vector<int> conv_strides = {1, 2, 2, 2, 2};
  int fc_hidden = 256;
};

// Default network of docs/weights-format.md with seeded uniform (He-scaled)
// weights, an orthonormal random int8 basis and a mean that decodes to a
// solid ellipsoid blob. Deterministic: integer RNG, IEEE sqrt only.
WeightsFile make_random_model(const RandomModelOptions& opt);

// A ModelDesc whose pointers lead into a WeightsFile kept alive here. Keep it
// in place (e.g. behind a unique_ptr): a copy's desc still points into the
// original.
struct LoadedModel {
  WeightsFile wf;
  ModelSpec spec;
  std::vector<LayerDesc> layers;
  std::vector<std::string> class_storage;
  std::vector<const char*> class_names;
  std::string name;
  ShapeLibrary library{};  // desc.library points here when the file has one
  ModelDesc desc{};
};
bool load_model(const WeightsFile& wf, const std::string& name,
                LoadedModel* out, std::string* err);

}  // namespace hbeo::codegen
