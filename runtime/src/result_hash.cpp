#include <cstring>

#include "hbeo/estimator.h"

namespace hbeo {
namespace {

// FNV-1a, byte by byte, over explicit little-endian words, so the hash does
// not depend on struct padding or host byte order.
struct Fnv {
  uint64_t h;
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      h ^= (v >> (8 * i)) & 0xFFu;
      h *= 0x100000001b3ull;
    }
  }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void f32(float v) {
    uint32_t b;
    std::memcpy(&b, &v, 4);
    u32(b);
  }
  void fs(const float* v, int n) {
    for (int i = 0; i < n; ++i) f32(v[i]);
  }
  void cand(const Candidate& c) {
    fs(c.r_crop, 3);
    f32(c.log_lik);
    f32(c.e_r);
    f32(c.log_post);
    i32(c.step);
  }
  void pose(const Pose& p) {
    fs(p.r, 3);
    fs(p.R, 9);
  }
};

}  // namespace

uint64_t result_hash(const Result& r, uint64_t h) {
  Fnv f{h};
  f.i32(static_cast<int32_t>(r.status));
  f.i32(r.steps_done);
  f.i32(r.budget);
  f.pose(r.map);
  f.pose(r.mle);
  f.i32(r.n_classes);
  f.i32(r.class_id);
  int nc = r.n_classes < 0 ? 0 : (r.n_classes > kMaxClasses ? kMaxClasses : r.n_classes);
  f.fs(r.class_prob, nc);
  f.i32(r.shape_dim);
  if (r.shape != nullptr && r.shape_dim > 0) f.fs(r.shape, r.shape_dim);
  int nt = r.n_top < 0 ? 0 : (r.n_top > kMaxTopK ? kMaxTopK : r.n_top);
  f.i32(nt);
  for (int i = 0; i < nt; ++i) f.cand(r.top[i]);
  f.cand(r.mle_candidate);
  f.fs(r.ray_R, 9);
  // Only with a shape library, so that every earlier golden keeps its bits.
  if (r.exemplar >= 0) {
    f.i32(r.exemplar);
    f.f32(r.exemplar_iou);
  }
  return f.h;
}

}  // namespace hbeo
