#include "hbeo/model.h"

#include "hbeo/shape_library.h"

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/sdf.h"
#include "runtime_internal.h"

namespace hbeo {
namespace {

using detail::finite;

Status bad(const char** why, const char* msg) {
  if (why) *why = msg;
  return Status::kBadModel;
}

}  // namespace

Status validate_model(const ModelDesc* m, const char** why) {
  if (why) *why = "model ok";
  if (m == nullptr) {
    if (why) *why = "model pointer is null";
    return Status::kInvalidArgument;
  }
  if (m->magic != kModelMagic) return bad(why, "model magic mismatch (not a model descriptor)");
  if (m->n_layers < 1 || m->n_layers > kMaxLayers || m->layers == nullptr)
    return bad(why, "model: layer count out of 1..kMaxLayers or no layer table");
  if (m->input < 4 || m->input > kMaxInput || m->input > kernels::kAdapterMaxCrop ||
      m->input > kernels::kSdfMaxDim || m->input > kernels::kRaycastMaxCrop)
    return bad(why, "model: input crop edge out of 4..kMaxInput");
  if (!finite(m->adapter_margin) || m->adapter_margin < 0.0f || m->adapter_margin > 1.0f)
    return bad(why, "model: adapter margin out of [0, 1]");
  if (!finite(m->adapter_background)) return bad(why, "model: adapter background not finite");
  if (m->n_classes < 1 || m->n_classes > kMaxClasses || m->class_names == nullptr)
    return bad(why, "model: class count out of 1..kMaxClasses or no class names");
  for (int i = 0; i < m->n_classes; ++i)
    if (m->class_names[i] == nullptr) return bad(why, "model: null class name");
  if ((m->no_pose_classes >> m->n_classes) != 0)
    return bad(why, "model: no_pose_classes names a class beyond n_classes");
  if (m->grid < 4 || m->grid > kernels::kMaxGrid || m->grid % 4 != 0)
    return bad(why, "model: grid must be a multiple of 4 in 4..64");
  if (m->shape_dim < 1 || m->shape_dim > kMaxShapeDim)
    return bad(why, "model: shape_dim out of 1..kMaxShapeDim");
  if (!finite(m->shape_threshold)) return bad(why, "model: shape threshold not finite");
  if (m->basis == nullptr || m->basis_scale == nullptr)
    return bad(why, "model: missing subspace basis or scale");
  if (m->head == HeadType::kMdn) {
    if (m->mdn_k < 1 || m->mdn_k > kernels::kGmmMaxComponents)
      return bad(why, "model: mdn components out of 1..8");
    if (!finite(m->mdn_var_eps) || !(m->mdn_var_eps > 0.0f))
      return bad(why, "model: mdn var_eps must be finite and > 0");
  } else if (m->head == HeadType::kRegression) {
    if (m->mdn_k != 0) return bad(why, "model: regression head with mdn components");
  } else {
    return bad(why, "model: unknown head type");
  }

  int h = m->input, w = m->input, c = 1;
  for (int i = 0; i < m->n_layers; ++i) {
    const LayerDesc& l = m->layers[i];
    if (l.weight == nullptr || l.bias == nullptr) return bad(why, "model: layer without weights");
    if (l.act != kernels::Act::kNone && l.act != kernels::Act::kRelu)
      return bad(why, "model: layer with unknown activation");
    if (l.kind == LayerKind::kConv) {
      if (l.in_h != h || l.in_w != w || l.in_c != c)
        return bad(why, "model: conv input shape does not chain from the previous layer");
      if (l.kernel < 1 || l.kernel > 7 || l.stride < 1 || l.stride > 4 || l.pad < 0 ||
          l.pad >= l.kernel || h + 2 * l.pad < l.kernel || w + 2 * l.pad < l.kernel)
        return bad(why, "model: conv kernel/stride/pad out of range");
      int oh = (h + 2 * l.pad - l.kernel) / l.stride + 1;
      int ow = (w + 2 * l.pad - l.kernel) / l.stride + 1;
      if (l.out_h != oh || l.out_w != ow || l.out_c < 1 || l.out_c > 4096)
        return bad(why, "model: conv output shape inconsistent");
    } else if (l.kind == LayerKind::kFc) {
      if (l.in_h != 1 || l.in_w != 1 || l.in_c != h * w * c)
        return bad(why, "model: fc input size does not match the previous layer");
      if (l.out_h != 1 || l.out_w != 1 || l.out_c < 1 || l.out_c > 65536)
        return bad(why, "model: fc output shape inconsistent");
    } else {
      return bad(why, "model: unknown layer kind");
    }
    h = l.out_h;
    w = l.out_w;
    c = l.out_c;
    if (static_cast<long long>(h) * w * c > (1LL << 24))
      return bad(why, "model: activation larger than 2^24 values");
  }
  const LayerDesc& head = m->layers[m->n_layers - 1];
  if (head.kind != LayerKind::kFc || head.act != kernels::Act::kNone)
    return bad(why, "model: the head must be fc with no activation");
  if (head.out_c != model_head_outputs(*m))
    return bad(why, "model: head size != shape_dim + classes + pose outputs");
  if (m->library != nullptr && !ok(validate_shape_library(m->library, *m, nullptr)))
    return bad(why, "model: its shape library does not fit it (grid, count, arrays or classes)");
  return Status::kOk;
}

}  // namespace hbeo
