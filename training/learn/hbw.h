// Export of a trained HbeoNet to the .hbw weights file (docs/weights-format.md:
// BatchNorm folded, HWIO convs, [in][out] fc, NCHW -> NHWC permutation of the
// first fc's inputs, target scale folded into the head), and a libtorch module
// rebuilt from a file for parity tests. Host only.
//
// The file itself is read and written only by codegen's weights library
// (codegen/weights_file.h, target hbeo_codegen_lib): write with
// codegen::write_weights, read with codegen::read_weights.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "net.h"
#include "subspace.h"
#include "weights_file.h"

namespace hbeo::learn {

// The trainer's name for the one in-memory weights file.
using HbwFile = codegen::WeightsFile;

struct ExportInfo {
  std::vector<std::string> classes;
  float adapter_margin = 0.1f, adapter_background = -1.0f;
  std::vector<float> target_mean, target_std;  // shape-target standardisation
  // Occupancy threshold of the decoded shape (the verifier's voxel grid).
  float shape_threshold = 0.5f;
  // Metadata `pose_classes`: the classes the runtime gives a pose for
  // (empty: the key is left out, every class).
  std::vector<std::string> pose_classes;
  std::vector<std::pair<std::string, std::string>> provenance;  // train.* keys
};

// An f32 tensor of the file as a libtorch tensor of its shape (a copy).
torch::Tensor f32_tensor(const codegen::Tensor& t);

// A layer descriptor ("conv k=3 s=2 ... act=relu"): its kind ("conv", "fc")
// and its key=value fields.
std::map<std::string, std::string> layer_fields(const std::string& desc, std::string* kind);

// Builds the file contents from a trained network (eval-mode BatchNorm).
HbwFile export_hbw(HbeoNet& net, const Subspace& sub, const ExportInfo& info);

// A plain libtorch network rebuilt from the file's layers and tensors
// (conv + bias + act, NHWC flatten before the first fc).
class HbwModule {
 public:
  bool load(const HbwFile& f, std::string* error);
  // crop: input x input floats, row-major; returns the raw head outputs.
  std::vector<float> forward(const float* crop) const;
  torch::Tensor forward(const torch::Tensor& x) const;  // [B,1,H,W]
  int input = 0;
 private:
  struct Layer {
    bool conv = false, relu = false;
    int stride = 1, pad = 0;
    torch::Tensor w, b;  // conv: OIHW; fc: [out][in]
  };
  std::vector<Layer> layers_;
};

}  // namespace hbeo::learn
