// Reader and writer of the hbeo weights file (`.hbw`, docs/weights-format.md):
// the project's only implementation of the format. Host only: the trainer's
// export (training/learn/hbw.h) writes it through write_weights, hbeo-codegen,
// hbeo-eval and the tests read it through read_weights / parse_weights.
// Errors are returned as false plus a message that names the offending field,
// never thrown, so the tools can print one clear line and exit non-zero.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "aligned.h"

namespace hbeo::codegen {

constexpr char kWeightsMagic[8] = {'H', 'B', 'E', 'O', 'W', 'T', '0', '1'};
constexpr uint32_t kWeightsVersion = 1;
constexpr std::size_t kTensorEntryBytes = 128;
constexpr std::size_t kTensorNameBytes = 64;
// A tensor name is 1..63 bytes of [A-Za-z_][A-Za-z0-9_.]* (NUL-padded to 64).
constexpr std::size_t kMaxTensorName = kTensorNameBytes - 1;
constexpr std::size_t kDataAlign = 64;
constexpr std::size_t kHeaderBytes = 32;
constexpr uint32_t kMaxTensorCount = 4096;
// Largest element count of one tensor; also bounds data_bytes (2^40).
constexpr uint64_t kMaxTensorElements = uint64_t(1) << 36;
constexpr uint64_t kMaxDataBytes = uint64_t(1) << 40;

enum class DType : uint32_t { kF32 = 1, kS8 = 2 };

std::size_t dtype_size(DType t);

struct Tensor {
  std::string name;
  DType dtype = DType::kF32;
  uint32_t ndim = 1;
  uint32_t shape[4] = {1, 1, 1, 1};
  AlignedVector<uint8_t> data;  // nbytes = numel * dtype_size; 64-byte aligned

  // Product of the used dimensions. Only meaningful for a tensor whose shape
  // passed checked_numel (every parsed tensor, every one serialize_weights or
  // parse_model accepts).
  std::size_t numel() const;
  const float* f32() const { return reinterpret_cast<const float*>(data.data()); }
  const int8_t* s8() const { return reinterpret_cast<const int8_t*>(data.data()); }
};

// One weights file in memory. Metadata keeps insertion order so that writing
// the same content twice gives the same bytes.
struct WeightsFile {
  std::vector<std::pair<std::string, std::string>> meta;
  std::vector<Tensor> tensors;

  // Replaces the value if the key exists, else appends.
  void set(const std::string& key, const std::string& value);
  const std::string* get(const std::string& key) const;
  const Tensor* find(const std::string& name) const;
  // Appends a tensor (shape given outermost first, 1..4 dims).
  Tensor& add_f32(const std::string& name, const std::vector<uint32_t>& shape,
                  const float* values);
  Tensor& add_s8(const std::string& name, const std::vector<uint32_t>& shape,
                 const int8_t* values);
};

// True for a name the format allows: 1..63 bytes, [A-Za-z_][A-Za-z0-9_.]*.
// Only such names reach the generated C++ (as identifiers, '.' -> '_').
bool valid_tensor_name(const std::string& name);
// True for a name docs/weights-format.md lists (layer.<i>.weight,
// layer.<i>.bias, subspace.basis, subspace.scale, subspace.mean, library.bits,
// library.class), for any i.
bool known_tensor_name(const std::string& name);
// Element count of ndim (1..4) dimensions, each >= 1, with every product
// checked before it is formed; false (and *out untouched) when a dimension is
// 0 or the count would exceed `limit`.
bool checked_numel(const uint32_t* shape, uint32_t ndim, uint64_t limit, uint64_t* out);

// CRC-32, IEEE 802.3 polynomial (reflected 0xEDB88320), same as zlib crc32.
uint32_t crc32_ieee(const uint8_t* data, std::size_t n, uint32_t crc = 0);

// Container level: header fields, sizes (each checked for overflow before it
// is used), CRC, metadata lines, tensor table entries (name pattern, dtype,
// ndim, shape, offset, nbytes, zero padding). Does not interpret the metadata
// or the tensor set (see parse_model for that).
bool parse_weights(const uint8_t* bytes, std::size_t n, WeightsFile* out,
                   std::string* err);
bool read_weights(const std::string& path, WeightsFile* out, std::string* err);
// Deterministic: tensors in order, each at the next multiple of 64 from D.
// Refuses what parse_weights would refuse (names, shapes, metadata bytes,
// duplicates), so a file it writes always reads back.
bool serialize_weights(const WeightsFile& wf, std::vector<uint8_t>* out,
                       std::string* err);
bool write_weights(const std::string& path, const WeightsFile& wf,
                   std::string* err);

// ---- Model level: the metadata keys and tensors of docs/weights-format.md.

struct LayerSpec {
  enum Kind { kConv = 0, kFc = 1 } kind = kConv;
  int k = 0, stride = 1, pad = 0;  // conv
  int cin = 0, cout = 0;           // conv channels, or fc in/out
  bool relu = false;
  // Filled by parse_model from the chain: input and output activation shape.
  int in_h = 1, in_w = 1, in_c = 0, out_h = 1, out_w = 1, out_c = 0;
};

struct ModelSpec {
  bool mdn = true;  // head: mdn or regression
  std::vector<std::string> classes;
  // Bit i set: the model gives no pose for classes[i] (metadata
  // `pose_classes` lists the others; absent: every class has a pose).
  uint32_t no_pose_classes = 0;
  int input = 64;
  float adapter_margin = 0.1f;
  float adapter_background = -1.0f;
  int grid = 32;
  int shape_dim = 64;
  float shape_threshold = 0.5f;
  int mdn_k = 5;
  float mdn_var_eps = 1e-4f;
  std::vector<LayerSpec> layers;
  bool has_mean = false;
  // Exemplars of the shape library (tensors library.bits, library.class;
  // hbeo::ShapeLibrary, docs/weights-format.md), 0: none.
  int library_count = 0;

  int pose_outputs() const { return mdn ? mdn_k * 7 : 3; }
  int head_outputs() const {
    return shape_dim + static_cast<int>(classes.size()) + pose_outputs();
  }
};

// Parses a layer line such as "conv k=3 s=2 p=1 cin=16 cout=32 act=relu".
bool parse_layer(const std::string& text, LayerSpec* out, std::string* err);
std::string format_layer(const LayerSpec& l);

// Checks every key and tensor against the graph: shapes chain, head size =
// shape_dim + classes + pose outputs, tensor shapes and dtypes, bounds, class
// names ([A-Za-z0-9_-], 1..31 bytes), tensor names (valid_tensor_name), and no
// tensor the format does not list for this graph.
bool parse_model(const WeightsFile& wf, ModelSpec* out, std::string* err);

// Writes the metadata keys for a spec (tensors are added separately).
void set_model_meta(const ModelSpec& spec, WeightsFile* wf);

// Float formatting that round-trips exactly and is the same on every host.
std::string format_float(float v);

}  // namespace hbeo::codegen
