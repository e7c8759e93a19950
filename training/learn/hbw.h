// The .hbw weights file (docs/weights-format.md): writer, reader, export of a
// trained HbeoNet (BatchNorm folded, HWIO convs, [in][out] fc, NCHW -> NHWC
// permutation of the first fc's inputs, target scale folded into the head),
// and a libtorch module rebuilt from a file for parity tests. Host only.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "net.h"
#include "subspace.h"

namespace hbeo::learn {

struct HbwTensor {
  std::string name;
  uint32_t dtype = 1;  // 1 f32, 2 s8
  std::vector<uint32_t> shape;
  std::vector<uint8_t> bytes;
  const float* f32() const { return reinterpret_cast<const float*>(bytes.data()); }
};

struct HbwFile {
  std::vector<std::pair<std::string, std::string>> meta;  // in file order
  std::vector<HbwTensor> tensors;
  const std::string* get(const std::string& key) const;
  const HbwTensor* tensor(const std::string& name) const;
};

uint32_t crc32_ieee(const uint8_t* p, size_t n, uint32_t crc = 0);
bool write_hbw(const std::string& path, const HbwFile& f, std::string* error);
bool read_hbw(const std::string& path, HbwFile* f, std::string* error);
// The same format written by this file's own code (used when codegen's
// library is absent, and to cross-check it in tests).
bool write_hbw_own(const std::string& path, const HbwFile& f, std::string* error);
bool read_hbw_own(const std::string& path, HbwFile* f, std::string* error);

struct ExportInfo {
  std::vector<std::string> classes;
  float adapter_margin = 0.1f, adapter_background = -1.0f;
  std::vector<float> target_mean, target_std;  // shape-target standardisation
  // Occupancy threshold of the decoded shape (the verifier's voxel grid).
  float shape_threshold = 0.5f;
  std::vector<std::pair<std::string, std::string>> provenance;  // train.* keys
};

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
