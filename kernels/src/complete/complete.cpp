// Shape completion from the observation (complete.h). Scalar reference:
// plain float ops in a fixed order, no FMA; the loops over k in the rank-1
// updates are element-wise, so a vectorising compiler keeps their bits. The
// fast path (complete_solve, complete_solve_next, complete_label with a
// scratch) batches the changed blocks and calls the dispatched kernels of
// complete_internal.h; the *_ref entry points keep the reference's own
// order of work, and every path gives the same bits.
#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/depth.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "complete_internal.h"
#include "hbeo/kernels/detmath.h"

namespace hbeo::kernels {

namespace {

bool finite(float x) { return (x - x) == 0.0f; }

bool model_ok(const CompleteModel& m) {
  return m.basis != nullptr && m.scale != nullptr && m.g >= 4 && m.g <= kMaxGrid && m.g % 2 == 0 &&
         m.d >= 1 && m.d <= kCompleteMaxDim;
}

// Coarse block b's averaged basis row w[0..d) and mean: the 8 fine voxels
// summed in (z, y, x) order (the int8 sum exactly), times scale / 8.
void block_row(const CompleteModel& m, int bx, int by, int bz, float* w, float* mean) {
  const int g = m.g;
  const std::size_t n = std::size_t(g) * g * g;
  const std::size_t v0 = (std::size_t(2 * bz) * g + std::size_t(2 * by)) * g + std::size_t(2 * bx);
  const std::size_t gg = std::size_t(g) * g;
  const std::size_t off[8] = {0, 1, std::size_t(g), std::size_t(g) + 1, gg, gg + 1, gg + g, gg + g + 1};
  for (int j = 0; j < m.d; ++j) {
    const int8_t* b = m.basis + std::size_t(j) * n + v0;
    int s = 0;
    for (int c = 0; c < 8; ++c) s += b[off[c]];
    w[j] = float(s) * (m.scale[j] * 0.125f);
  }
  float mu = 0.0f;
  if (m.mean != nullptr) {
    const float* p = m.mean + v0;
    for (int c = 0; c < 8; ++c) mu = mu + p[off[c]];
    mu = mu * 0.125f;
  }
  *mean = mu;
}

// A[j][k] -= a * w[j] * w[k] for k >= j (upper triangle, full storage).
void rank1(int d, float a, const float* __restrict w, float* __restrict A) {
  for (int j = 0; j < d; ++j) {
    const float aw = a * w[j];
    float* __restrict row = A + std::size_t(j) * d;
    for (int k = j; k < d; ++k) row[k] = row[k] - aw * w[k];
  }
}

// x^T A x with A symmetric, upper triangle stored: diagonal terms, then
// twice the off-diagonal ones, row by row.
float quad(int d, const float* A, const float* x) {
  float diag = 0.0f, off = 0.0f;
  for (int j = 0; j < d; ++j) {
    const float* row = A + std::size_t(j) * d;
    diag = diag + row[j] * x[j] * x[j];
    float s = 0.0f;
    for (int k = j + 1; k < d; ++k) s = s + row[k] * x[k];
    off = off + x[j] * s;
  }
  return diag + 2.0f * off;
}

float dot(int d, const float* a, const float* b) {
  float s = 0.0f;
  for (int j = 0; j < d; ++j) s = s + a[j] * b[j];
  return s;
}

}  // namespace

// The rows of block_row for every block of the block row (by, bz): w[bx * d
// + j] and mean[bx], the same bits, read as 4 contiguous fine rows per j.
void complete_block_line_ref(const CompleteModel& m, int by, int bz, float* w, float* mean) {
  const int g = m.g, gc = g / 2, d = m.d;
  const std::size_t n = std::size_t(g) * g * g;
  const std::size_t v0 = (std::size_t(2 * bz) * g + std::size_t(2 * by)) * g;
  const std::size_t gg = std::size_t(g) * g;
  for (int j = 0; j < d; ++j) {
    const int8_t* r0 = m.basis + std::size_t(j) * n + v0;
    const int8_t* r1 = r0 + g;
    const int8_t* r2 = r0 + gg;
    const int8_t* r3 = r2 + g;
    const float sc = m.scale[j] * 0.125f;
    for (int bx = 0; bx < gc; ++bx) {
      const int x = 2 * bx;
      const int s = r0[x] + r0[x + 1] + r1[x] + r1[x + 1] + r2[x] + r2[x + 1] + r3[x] + r3[x + 1];
      w[std::size_t(bx) * d + j] = float(s) * sc;
    }
  }
  complete_block_line_mean(m, by, bz, mean);
}

void complete_block_line_mean(const CompleteModel& m, int by, int bz, float* mean) {
  const int g = m.g, gc = g / 2;
  const std::size_t v0 = (std::size_t(2 * bz) * g + std::size_t(2 * by)) * g;
  const std::size_t gg = std::size_t(g) * g;
  const std::size_t off[8] = {0, 1, std::size_t(g), std::size_t(g) + 1, gg, gg + 1, gg + g, gg + g + 1};
  for (int bx = 0; bx < gc; ++bx) {
    float mu = 0.0f;
    if (m.mean != nullptr) {
      const float* p = m.mean + v0 + std::size_t(2 * bx);
      for (int c = 0; c < 8; ++c) mu = mu + p[off[c]];
      mu = mu * 0.125f;
    }
    mean[bx] = mu;
  }
}

// rank1's loop with its products a * w[j] given (AW): the same operations.
void complete_rank_update_ref(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                              float* A) {
  for (int t = 0; t < n; ++t) {
    const float* __restrict w = W + std::size_t(idx[t]) * d;
    const float* aw = AW + std::size_t(t) * d;
    for (int j = 0; j < d; ++j) {
      float* __restrict row = A + std::size_t(j) * d;
      for (int k = j; k < d; ++k) row[k] = row[k] - aw[j] * w[k];
    }
  }
}

Status complete_gram(const CompleteModel& m, CompleteGram* out, void* scratch) {
  if (out == nullptr || scratch == nullptr || !model_ok(m) ||
      reinterpret_cast<std::uintptr_t>(scratch) % alignof(double) != 0)
    return Status::kInvalidArgument;
  const int d = m.d, gc = m.g / 2;
  out->d = d;
  out->gc = gc;
  double* G = static_cast<double*>(scratch);
  double* h = G + kCompleteMaxDim * kCompleteMaxDim;
  for (int i = 0; i < kCompleteMaxDim * kCompleteMaxDim + kCompleteMaxDim; ++i) G[i] = 0.0;
  double c = 0.0;
  float w[kCompleteMaxDim];
  for (int bz = 0; bz < gc; ++bz)
    for (int by = 0; by < gc; ++by)
      for (int bx = 0; bx < gc; ++bx) {
        float mu = 0.0f;
        block_row(m, bx, by, bz, w, &mu);
        for (int j = 0; j < d; ++j) {
          const double wj = 8.0 * double(w[j]);
          double* row = G + j * d;
          for (int k = j; k < d; ++k) row[k] = row[k] + wj * double(w[k]);
          h[j] = h[j] + 8.0 * double(mu) * double(w[j]);
        }
        c = c + 8.0 * double(mu) * double(mu);
      }
  int p = 0;
  for (int j = 0; j < d; ++j)
    for (int k = j; k < d; ++k) out->G[p++] = float(G[j * d + k]);
  for (int j = 0; j < d; ++j) out->h[j] = float(h[j]);
  out->c = float(c);
  return Status::kOk;
}

Status complete_align(const float* crop_depth, const uint8_t* crop_mask, const uint8_t* sil,
                      const float* depth, int size, const OrthoFit& fit, float* scratch,
                      CompleteAlign* out) {
  if (crop_depth == nullptr || crop_mask == nullptr || sil == nullptr || depth == nullptr ||
      scratch == nullptr || out == nullptr || size < 1 || !(fit.side > 0.0f) || !finite(fit.side))
    return Status::kInvalidArgument;
  const int px = size * size;
  const float zmin = render_near_depth(sil, depth, px);
  const int n = depth_differences(crop_depth, crop_mask, sil, depth, px, zmin, fit.side, scratch);
  if (n == 0) return Status::kEmptyMask;
  const float med = nth_smallest_f32(scratch, n, n / 2);
  out->center[0] = fit.center[0];
  out->center[1] = fit.center[1];
  out->side = fit.side;
  out->z0 = zmin - med * fit.side;
  return Status::kOk;
}

void complete_pixel_classes(const uint8_t* mask, int size, uint8_t* cls) {
  for (int v = 0; v < size; ++v)
    for (int u = 0; u < size; ++u) {
      const int p = v * size + u;
      if (mask[p] != 0) {
        cls[p] = 1;
        continue;
      }
      uint8_t c = 0;
      for (int dv = -1; dv <= 1 && c == 0; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= size || vv >= size) continue;
          if (mask[vv * size + uu] != 0) {
            c = 2;
            break;
          }
        }
      cls[p] = c;
    }
}

Status complete_label_ref(const float* crop_depth, const uint8_t* cls, int size, int g,
                          const float R[9], const CompleteAlign& a, CompleteLabels* out) {
  if (!complete_detail::label_args_ok(crop_depth, cls, size, g, R, a, out))
    return Status::kInvalidArgument;
  const int gc = g / 2;
  const std::size_t nb = std::size_t(gc) * gc * gc;
  std::memset(out->n_occ, 0, nb);
  std::memset(out->n_free, 0, nb);
  int n_occ = 0, n_free = 0, n_unk = 0;
  const float fs = float(size);
  const float k = fs / a.side;  // pixels per object unit
  const float half = 0.5f * fs;
  const float fg = float(g);
  float c[kMaxGrid];
  for (int i = 0; i < g; ++i) c[i] = (float(i) + 0.5f) / fg - 0.5f;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y) {
      // The row's constant part of p_cam = R p.
      const float ax = R[1] * c[y] + R[2] * c[z];
      const float ay = R[4] * c[y] + R[5] * c[z];
      const float az = R[7] * c[y] + R[8] * c[z];
      const std::size_t brow = (std::size_t(z / 2) * gc + std::size_t(y / 2)) * gc;
      for (int x = 0; x < g; ++x) {
        const float qx = R[0] * c[x] + ax;
        const float qy = R[3] * c[x] + ay;
        const float qz = R[6] * c[x] + az;
        const float fu = (qx - a.center[0]) * k + half;
        const float fv = (qy - a.center[1]) * k + half;
        int label = 0;  // 0 free, 1 occupied, 2 unknown
        if (fu >= 0.0f && fu < fs && fv >= 0.0f && fv < fs) {
          int u = int(fu), v = int(fv);
          if (u >= size) u = size - 1;
          if (v >= size) v = size - 1;
          const int p = v * size + u;
          if (cls[p] == 2) {
            label = 2;
          } else if (cls[p] == 1) {
            const float zs = a.z0 + crop_depth[p] * a.side;
            const float dz = (qz - zs) * fg;
            if (dz < -0.5f)
              label = 0;
            else if (dz >= 0.25f && dz <= 1.5f)
              label = 1;
            else
              label = 2;
          }
        }
        const std::size_t b = brow + std::size_t(x / 2);
        if (label == 0) {
          ++out->n_free[b];
          ++n_free;
        } else if (label == 1) {
          ++out->n_occ[b];
          ++n_occ;
        } else {
          ++n_unk;
        }
      }
    }
  out->occupied = n_occ;
  out->free = n_free;
  out->unknown = n_unk;
  return Status::kOk;
}

Status complete_label_ref8(const float* crop_depth, const uint8_t* cls, int size, int g,
                           const float R[9], const CompleteAlign& a, CompleteLabels* out,
                           float* /*table*/) {
  return complete_label_ref(crop_depth, cls, size, g, R, a, out);
}

Status complete_label(const float* crop_depth, const uint8_t* cls, int size, int g,
                      const float R[9], const CompleteAlign& a, CompleteLabels* out) {
  return complete_label_ref(crop_depth, cls, size, g, R, a, out);
}

namespace {

// The sums of one label set, kept between candidates (CompleteState::sums):
// GK, Go (upper, full storage), then hK, ho, ao, then cK, so_m, so_m2.
struct Sums {
  float *GK, *Go, *hK, *ho, *ao, *scal;
};
Sums sums_at(float* s, int d) {
  const std::size_t dd = std::size_t(d) * d;
  return Sums{s, s + dd, s + 2 * dd, s + 2 * dd + d, s + 2 * dd + 2 * d, s + 2 * dd + 3 * d};
}

void sums_reset(const CompleteGram& gram, int d, const Sums& S) {
  int p = 0;
  for (int j = 0; j < d; ++j) {
    for (int k = 0; k < j; ++k) S.GK[j * d + k] = 0.0f;
    for (int k = j; k < d; ++k) S.GK[j * d + k] = gram.G[p++];
  }
  std::memset(S.Go, 0, sizeof(float) * std::size_t(d) * d);
  for (int j = 0; j < d; ++j) {
    S.hK[j] = gram.h[j];
    S.ho[j] = 0.0f;
    S.ao[j] = 0.0f;
  }
  S.scal[0] = gram.c;
  S.scal[1] = 0.0f;
  S.scal[2] = 0.0f;
}

// Moves the sums from the labels (old_occ, old_free) (null: every block free)
// to lab's: each block whose counts changed adds its change (complete.h).
// The reference: block by block, a rank-1 update each.
void sums_update_ref(const CompleteModel& m, const CompleteLabels& lab, const uint8_t* old_occ,
                 const uint8_t* old_free, float* w, const Sums& S) {
  const int d = m.d, gc = m.g / 2;
  float cK = S.scal[0], so_m = S.scal[1], so_m2 = S.scal[2];
  float* line_mean = w + std::size_t(gc) * d;
  for (int bz = 0; bz < gc; ++bz)
    for (int by = 0; by < gc; ++by) {
      const std::size_t b0 = (std::size_t(bz) * gc + std::size_t(by)) * gc;
      int changed = 0;
      for (int bx = 0; bx < gc; ++bx) {
        const std::size_t b = b0 + std::size_t(bx);
        const int no = lab.n_occ[b], u = 8 - no - lab.n_free[b];
        const int no0 = old_occ != nullptr ? old_occ[b] : 0;
        const int u0 = old_occ != nullptr ? 8 - no0 - old_free[b] : 0;
        changed += (u != u0 || no != no0);
      }
      if (changed == 0) continue;
      // Few changed blocks: gather each one; more: the whole line at once.
      const bool line = changed >= 2;
      if (line) complete_block_line_ref(m, by, bz, w, line_mean);
      for (int bx = 0; bx < gc; ++bx) {
        const std::size_t b = b0 + std::size_t(bx);
        const int no = lab.n_occ[b], u = 8 - no - lab.n_free[b];
        const int no0 = old_occ != nullptr ? old_occ[b] : 0;
        const int u0 = old_occ != nullptr ? 8 - no0 - old_free[b] : 0;
        const int du = u - u0, dno = no - no0;
        if (du == 0 && dno == 0) continue;
        float mu = 0.0f;
        float* wb = w;
        if (line) {
          wb = w + std::size_t(bx) * d;
          mu = line_mean[bx];
        } else {
          block_row(m, bx, by, bz, w, &mu);
        }
        if (du != 0) {
          const float fu = float(du);
          rank1(d, fu, wb, S.GK);
          const float um = fu * mu;
          for (int j = 0; j < d; ++j) S.hK[j] = S.hK[j] - um * wb[j];
          cK = cK - um * mu;
        }
        if (dno != 0) {
          const float fo = float(dno);
          rank1(d, -fo, wb, S.Go);
          const float om = fo * mu;
          for (int j = 0; j < d; ++j) {
            S.ao[j] = S.ao[j] + fo * wb[j];
            S.ho[j] = S.ho[j] + om * wb[j];
          }
          so_m2 = so_m2 + om * mu;
          so_m = so_m + om;
        }
      }
    }
  S.scal[0] = cK;
  S.scal[1] = so_m;
  S.scal[2] = so_m2;
}

// How many blocks' rows a batch holds at most (the index lists' size).
constexpr int kBatchMax = 64;

// One block row's count changes (du: unknown, dno: occupied) per block.
struct LineChange {
  int du[kMaxGrid / 2], dno[kMaxGrid / 2];
  int changed, last;  // how many blocks changed; the last of them
};

void line_change(const CompleteLabels& lab, const uint8_t* old_occ, const uint8_t* old_free,
                 int gc, std::size_t b0, LineChange* c) {
  c->changed = 0;
  c->last = 0;
  for (int bx = 0; bx < gc; ++bx) {
    const std::size_t b = b0 + std::size_t(bx);
    const int no = lab.n_occ[b], u = 8 - no - lab.n_free[b];
    const int no0 = old_occ != nullptr ? old_occ[b] : 0;
    const int u0 = old_occ != nullptr ? 8 - no0 - old_free[b] : 0;
    c->du[bx] = u - u0;
    c->dno[bx] = no - no0;
    if (c->du[bx] != 0 || c->dno[bx] != 0) {
      ++c->changed;
      c->last = bx;
    }
  }
}

// sums_update_ref's sums, the same bits: the changed blocks' rows are
// gathered in block order into a batch (in the solve's work area, w_floats
// floats; the factor is not built yet), then each matrix takes the whole
// batch in one rank-n update (complete_rank_update, dispatched) and the
// vectors and scalars take its rows in order. Every accumulator sees the
// reference's operations in the reference's order.
void sums_update_fast(const CompleteModel& m, const CompleteLabels& lab, const uint8_t* old_occ,
                      const uint8_t* old_free, float* w, std::size_t w_floats, const Sums& S) {
  const int d = m.d, gc = m.g / 2;
  std::size_t skip = (32 - reinterpret_cast<std::uintptr_t>(w) % 32) % 32 / sizeof(float);
  if (skip > w_floats) skip = w_floats;
  // Per batch row: its basis row (d), its products for one matrix (d), its mean.
  const std::size_t dpad = (std::size_t(d) + 7) / 8 * 8;
  int cap = int((w_floats - skip) / (dpad + std::size_t(d) + 1));
  if (cap > kBatchMax) cap = kBatchMax;
  if (cap < gc) {  // a line of rows does not fit: the reference
    sums_update_ref(m, lab, old_occ, old_free, w, S);
    return;
  }
  float* AW = w + skip;  // cap x dpad, 32-byte aligned rows
  float* W = AW + std::size_t(cap) * dpad;
  float* mu = W + std::size_t(cap) * d;
  uint8_t idx_k[kBatchMax] = {}, idx_o[kBatchMax] = {};
  float a_k[kBatchMax] = {}, a_o[kBatchMax] = {}, f_u[kBatchMax] = {}, f_o[kBatchMax] = {};
  int n = 0, n_k = 0, n_o = 0;
  float cK = S.scal[0], so_m = S.scal[1], so_m2 = S.scal[2];
  // AW rows t: a[t] * w[j] of the batch row idx[t] (rank1's products).
  auto products = [&](int nt, const uint8_t* idx, const float* a) {
    for (int t = 0; t < nt; ++t) {
      const float* __restrict wb = W + std::size_t(idx[t]) * d;
      float* __restrict aw = AW + std::size_t(t) * d;
      const float at = a[t];
      for (int j = 0; j < d; ++j) aw[j] = at * wb[j];
    }
  };
  auto flush = [&]() {
    products(n_k, idx_k, a_k);
    complete_rank_update(d, n_k, AW, W, idx_k, S.GK);
    products(n_o, idx_o, a_o);
    complete_rank_update(d, n_o, AW, W, idx_o, S.Go);
    for (int t = 0; t < n; ++t) {
      const float* __restrict wb = W + std::size_t(t) * d;
      const float mb = mu[t];
      if (f_u[t] != 0.0f) {
        const float um = f_u[t] * mb;
        float* __restrict hK = S.hK;
        for (int j = 0; j < d; ++j) hK[j] = hK[j] - um * wb[j];
        cK = cK - um * mb;
      }
      if (f_o[t] != 0.0f) {
        const float fo = f_o[t], om = fo * mb;
        float* __restrict ao = S.ao;
        float* __restrict ho = S.ho;
        for (int j = 0; j < d; ++j) {
          ao[j] = ao[j] + fo * wb[j];
          ho[j] = ho[j] + om * wb[j];
        }
        so_m2 = so_m2 + om * mb;
        so_m = so_m + om;
      }
    }
    n = n_k = n_o = 0;
  };
  // Row t of the batch is a block with these count changes.
  auto record = [&](int t, int du, int dno) {
    f_u[t] = float(du);
    f_o[t] = float(dno);
    if (du != 0) {
      idx_k[n_k] = uint8_t(t);
      a_k[n_k++] = float(du);
    }
    if (dno != 0) {
      idx_o[n_o] = uint8_t(t);
      a_o[n_o++] = -float(dno);
    }
  };
  LineChange c;
  for (int bz = 0; bz < gc; ++bz)
    for (int by = 0; by < gc; ++by) {
      line_change(lab, old_occ, old_free, gc, (std::size_t(bz) * gc + std::size_t(by)) * gc, &c);
      if (c.changed == 0) continue;
      if (c.changed == 1) {  // one block: gather its row
        if (n + 1 > cap) flush();
        block_row(m, c.last, by, bz, W + std::size_t(n) * d, mu + n);
        record(n, c.du[c.last], c.dno[c.last]);
        ++n;
        continue;
      }
      // More: the whole line, then the changed rows kept, in order.
      if (n + gc > cap) flush();
      complete_block_line(m, by, bz, W + std::size_t(n) * d, mu + n);
      int t = n;
      for (int bx = 0; bx < gc; ++bx) {
        if (c.du[bx] == 0 && c.dno[bx] == 0) continue;
        const int src = n + bx;
        if (src != t) {
          std::memcpy(W + std::size_t(t) * d, W + std::size_t(src) * d,
                      sizeof(float) * std::size_t(d));
          mu[t] = mu[src];
        }
        record(t, c.du[bx], c.dno[bx]);
        ++t;
      }
      n = t;
    }
  flush();
  S.scal[0] = cK;
  S.scal[1] = so_m;
  S.scal[2] = so_m2;
}

// (GK + lambda I) o = ao - hK + lambda prior by Cholesky, then the residuals.
// kRows false: the reference's loops. kRows true: the Cholesky's row j and
// the forward substitution updated a whole row of U at a time (contiguous,
// so a compiler's vectors run across k), each element still taking its
// terms in i order: the same operations, the same bits.
template <bool kRows>
Status solve_sums(int d, const Sums& S, const CompleteLabels& lab, const float* prior, float lambda,
                  float* work, float* coeff, CompleteFit* out) {
  const std::size_t dd = std::size_t(d) * d;
  float* U = work;
  float* rhs = U + dd;
  float* o = rhs + d;
  float* t = o + d;
  float* gk = t + d;
  float* go = gk + d;
  const float* GK = S.GK;
  for (int j = 0; j < d; ++j) rhs[j] = (S.ao[j] - S.hK[j]) + lambda * prior[j];
  for (int j = 0; j < d; ++j) {
    float s = GK[j * d + j] + lambda;
    for (int i = 0; i < j; ++i) s = s - U[i * d + j] * U[i * d + j];
    if (!(s > 0.0f) || !finite(s)) return Status::kInvalidArgument;
    const float piv = sqrt_f32(s);
    U[j * d + j] = piv;
    if (kRows) {
      float* __restrict uj = U + std::size_t(j) * d;
      for (int k = j + 1; k < d; ++k) uj[k] = GK[j * d + k];
      for (int i = 0; i < j; ++i) {
        const float* __restrict ui = U + std::size_t(i) * d;
        const float uij = ui[j];
        for (int k = j + 1; k < d; ++k) uj[k] = uj[k] - uij * ui[k];
      }
      for (int k = j + 1; k < d; ++k) uj[k] = uj[k] / piv;
    } else {
      for (int k = j + 1; k < d; ++k) {
        float a = GK[j * d + k];
        for (int i = 0; i < j; ++i) a = a - U[i * d + j] * U[i * d + k];
        U[j * d + k] = a / piv;
      }
    }
  }
  if (kRows) {  // U^T t = rhs, t[j] taking its terms in i order
    for (int j = 0; j < d; ++j) t[j] = rhs[j];
    for (int i = 0; i < d; ++i) {
      const float* __restrict ui = U + std::size_t(i) * d;
      const float ti = t[i] / ui[i];
      t[i] = ti;
      for (int j = i + 1; j < d; ++j) t[j] = t[j] - ui[j] * ti;
    }
  } else {
    for (int j = 0; j < d; ++j) {  // U^T t = rhs
      float s = rhs[j];
      for (int i = 0; i < j; ++i) s = s - U[i * d + j] * t[i];
      t[j] = s / U[j * d + j];
    }
  }
  for (int j = d - 1; j >= 0; --j) {  // U o = t
    float s = t[j];
    for (int k = j + 1; k < d; ++k) s = s - U[j * d + k] * o[k];
    o[j] = s / U[j * d + j];
  }
  const float n_occ = float(lab.occupied);
  for (int j = 0; j < d; ++j) {
    gk[j] = S.hK[j] - S.ao[j];
    go[j] = S.ho[j] - S.ao[j];
  }
  const float cK = S.scal[0], so_m = S.scal[1], so_m2 = S.scal[2];
  const float ssr_k = quad(d, GK, o) + 2.0f * dot(d, o, gk) + ((cK - 2.0f * so_m) + n_occ);
  const float ssr_o = quad(d, S.Go, o) + 2.0f * dot(d, o, go) + ((so_m2 - 2.0f * so_m) + n_occ);
  const float ssr_f = ssr_k - ssr_o;
  auto mean = [](float s, int n) { return n > 0 ? (s > 0.0f ? s : 0.0f) / float(n) : 0.0f; };
  out->res_occ = mean(ssr_o, lab.occupied);
  out->res_free = mean(ssr_f, lab.free);
  out->res_known = mean(ssr_k, lab.occupied + lab.free);
  out->residual = 0.5f * (out->res_occ + out->res_free);
  if (!finite(out->residual) || !finite(out->res_known)) return Status::kInvalidArgument;
  if (coeff != nullptr)
    for (int j = 0; j < d; ++j) coeff[j] = o[j];
  return Status::kOk;
}

bool solve_args_ok(const CompleteModel& m, const CompleteGram& gram, const CompleteLabels& lab,
                   const float* prior, float lambda, const float* scratch, CompleteFit* out) {
  return model_ok(m) && prior != nullptr && scratch != nullptr && out != nullptr &&
         lab.n_occ != nullptr && lab.n_free != nullptr && gram.d == m.d && gram.gc == m.g / 2 &&
         lambda > 0.0f && finite(lambda);
}

}  // namespace

namespace {

Status solve_fresh(const CompleteModel& m, const CompleteGram& gram, const CompleteLabels& lab,
                   const float* prior, float lambda, float* scratch, std::size_t scratch_floats,
                   float* coeff, CompleteFit* out, bool ref) {
  if (!solve_args_ok(m, gram, lab, prior, lambda, scratch, out) ||
      scratch_floats < complete_solve_scratch_floats(m.d))
    return Status::kInvalidArgument;
  const int d = m.d;
  const Sums S = sums_at(scratch, d);
  float* w = scratch + complete_state_floats(d);  // line rows, then the solve's work
  sums_reset(gram, d, S);
  if (ref)
    sums_update_ref(m, lab, nullptr, nullptr, w, S);
  else
    sums_update_fast(m, lab, nullptr, nullptr, w, complete_work_floats(d), S);
  float* work = w + complete_line_floats(d);
  return ref ? solve_sums<false>(d, S, lab, prior, lambda, work, coeff, out)
             : solve_sums<true>(d, S, lab, prior, lambda, work, coeff, out);
}

Status solve_next(const CompleteModel& m, const CompleteGram& gram, const CompleteLabels& lab,
                  const float* prior, float lambda, CompleteState* state, float* scratch,
                  std::size_t scratch_floats, float* coeff, CompleteFit* out, bool ref) {
  if (!solve_args_ok(m, gram, lab, prior, lambda, scratch, out) || state == nullptr ||
      state->sums == nullptr || state->n_occ == nullptr || state->n_free == nullptr ||
      scratch_floats < complete_work_floats(m.d))
    return Status::kInvalidArgument;
  const int d = m.d, gc = m.g / 2;
  const std::size_t nb = std::size_t(gc) * gc * gc;
  const Sums S = sums_at(state->sums, d);
  if (!state->valid) sums_reset(gram, d, S);
  const uint8_t* old_occ = state->valid ? state->n_occ : nullptr;
  if (ref)
    sums_update_ref(m, lab, old_occ, state->n_free, scratch, S);
  else
    sums_update_fast(m, lab, old_occ, state->n_free, scratch, complete_work_floats(d), S);
  std::memcpy(state->n_occ, lab.n_occ, nb);
  std::memcpy(state->n_free, lab.n_free, nb);
  state->valid = true;
  float* work = scratch + complete_line_floats(d);
  return ref ? solve_sums<false>(d, S, lab, prior, lambda, work, coeff, out)
             : solve_sums<true>(d, S, lab, prior, lambda, work, coeff, out);
}

}  // namespace

Status complete_solve(const CompleteModel& m, const CompleteGram& gram, const CompleteLabels& lab,
                      const float* prior, float lambda, float* scratch, std::size_t scratch_floats,
                      float* coeff, CompleteFit* out) {
  return solve_fresh(m, gram, lab, prior, lambda, scratch, scratch_floats, coeff, out, false);
}

Status complete_solve_ref(const CompleteModel& m, const CompleteGram& gram,
                          const CompleteLabels& lab, const float* prior, float lambda,
                          float* scratch, std::size_t scratch_floats, float* coeff,
                          CompleteFit* out) {
  return solve_fresh(m, gram, lab, prior, lambda, scratch, scratch_floats, coeff, out, true);
}

Status complete_solve_next(const CompleteModel& m, const CompleteGram& gram,
                           const CompleteLabels& lab, const float* prior, float lambda,
                           CompleteState* state, float* scratch, std::size_t scratch_floats,
                           float* coeff, CompleteFit* out) {
  return solve_next(m, gram, lab, prior, lambda, state, scratch, scratch_floats, coeff, out, false);
}

Status complete_solve_next_ref(const CompleteModel& m, const CompleteGram& gram,
                               const CompleteLabels& lab, const float* prior, float lambda,
                               CompleteState* state, float* scratch, std::size_t scratch_floats,
                               float* coeff, CompleteFit* out) {
  return solve_next(m, gram, lab, prior, lambda, state, scratch, scratch_floats, coeff, out, true);
}

}  // namespace hbeo::kernels
