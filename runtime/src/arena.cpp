#include <cstddef>

#include "hbeo/estimator.h"
#include "hbeo/kernels/sdf.h"
#include "runtime_internal.h"

namespace hbeo {
namespace {

constexpr std::size_t kAlign = 64;
std::size_t up(std::size_t x) { return (x + kAlign - 1) / kAlign * kAlign; }

}  // namespace

Status plan_arena(const ModelDesc& m, Backend backend, ArenaPlan* p) {
  if (p == nullptr) return Status::kInvalidArgument;
  *p = ArenaPlan{};
  const char* why = nullptr;
  Status s = validate_model(&m, &why);
  if (!ok(s)) return s;

  // Ping-pong holds every layer output but the head's (which has its own).
  std::size_t act = 1;
  for (int i = 0; i + 1 < m.n_layers; ++i) {
    const LayerDesc& l = m.layers[i];
    std::size_t n = std::size_t(l.out_h) * l.out_w * l.out_c;
    if (n > act) act = n;
  }
  const std::size_t px = std::size_t(m.input) * m.input;
  const std::size_t vox = std::size_t(m.grid) * m.grid * m.grid;
  // Options::mirror_tta decodes its second shape into act[0].
  if (act < vox) act = vox;

  std::size_t at = 0;
  auto take = [&](std::size_t bytes) {
    std::size_t o = up(at);
    at = o + bytes;
    return o;
  };
  p->act[0] = take(act * sizeof(float));
  p->act[1] = take(act * sizeof(float));
  p->head = take(std::size_t(model_head_outputs(m)) * sizeof(float));
  p->in_depth = take(px * sizeof(float));
  p->crop_mask = take(px);
  p->in_sdf = take(px * sizeof(float));
  p->shape = take(vox * sizeof(float));
  p->grid = take(sizeof(kernels::VoxelGrid));
  p->sil = take(px);
  p->cand_depth = take(px * sizeof(float));
  p->cand_sdf = take(px * sizeof(float));
  p->sdf_scratch_bytes = kernels::sdf_scratch_bytes(m.input, m.input);
  p->sdf_scratch = take(p->sdf_scratch_bytes);
  p->top = take(std::size_t(kMaxTopK) * sizeof(Candidate));
  if (backend == Backend::kXnnpack) {
    p->backend_bytes = detail::xnn_net_bytes(m);
    if (p->backend_bytes == 0) return Status::kBackendError;
    p->backend = take(p->backend_bytes);
  } else if (backend != Backend::kReference) {
    return Status::kInvalidArgument;
  }
  p->total = at;
  return Status::kOk;
}

std::size_t arena_bytes(const ModelDesc& m, Backend backend) {
  ArenaPlan p;
  return ok(plan_arena(m, backend, &p)) ? p.total : 0;
}

}  // namespace hbeo
