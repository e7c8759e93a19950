// Model descriptor: what hbeo-codegen emits as a constexpr object next to the
// weight arrays (NAME_model.h). Plain data with pointers to const arrays, so
// a model lives in flash and the estimator only reads it.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/status.h"

namespace hbeo {

// Runtime bounds on a model (the weights-file checks of codegen use the same).
constexpr int kMaxLayers = 32;
constexpr int kMaxClasses = 16;
constexpr int kMaxShapeDim = 1024;
constexpr int kMaxInput = 128;  // crop edge; kernels::kAdapterMaxCrop
constexpr int kMaxClassName = 32;

enum class LayerKind : uint8_t { kConv = 0, kFc = 1 };
enum class HeadType : uint8_t { kMdn = 0, kRegression = 1 };

struct LayerDesc {
  LayerKind kind;
  kernels::Act act;
  int kernel, stride, pad;  // conv only (0 for fc)
  int in_h, in_w, in_c;     // fc: 1, 1, in
  int out_h, out_w, out_c;  // fc: 1, 1, out
  const float* weight;      // conv HWIO, fc [in][out] (nn.h)
  const float* bias;        // [out_c]
};

struct ShapeLibrary;  // shape_library.h

struct ModelDesc {
  uint32_t magic;           // kModelMagic; guards against a garbage pointer
  const char* name;
  int n_layers;
  const LayerDesc* layers;
  int input;                // crop edge; the network input is input x input x 1
  float adapter_margin;
  float adapter_background;
  int n_classes;
  const char* const* class_names;
  int grid;                 // decoded voxel grid edge
  int shape_dim;            // d
  float shape_threshold;
  HeadType head;
  int mdn_k;                // K (mdn only; 0 for regression)
  float mdn_var_eps;
  const int8_t* basis;      // [d][grid^3]
  const float* basis_scale; // [d]
  const float* shape_mean;  // [grid^3] or null
  uint32_t weights_crc;     // CRC-32 of the source weights file
  // Bit i set: the model gives no pose for class i (weights metadata
  // `pose_classes`): an object classified so ends begin() with
  // Status::kPoseUnsupported (Options::pose_classes_only). 0: every class.
  uint32_t no_pose_classes = 0;
  // The model's shape library (shape_library.h; weights tensors library.bits
  // and library.class), or null: Options::retrieval raycasts its exemplar
  // of the predicted class that best overlaps the decoded shape.
  const ShapeLibrary* library = nullptr;
};

constexpr uint32_t kModelMagic = 0x4842454Fu;  // "HBEO"

// Head vector layout (docs/weights-format.md).
constexpr int model_pose_outputs(const ModelDesc& m) {
  return m.head == HeadType::kMdn ? m.mdn_k * 7 : 3;
}
constexpr int model_head_outputs(const ModelDesc& m) {
  return m.shape_dim + m.n_classes + model_pose_outputs(m);
}

// Every field against the bounds and the layer chain. kBadModel on any
// inconsistency, with a static message in *why (may be null).
Status validate_model(const ModelDesc* m, const char** why);

}  // namespace hbeo
