// AVX2 span of parallel rays (raycast_internal.h): eight rays at a time, each
// lane running trace() step for step (the same float ops in the same order,
// mul and add two roundings, no FMA), the walk of a lane ending where the
// scalar one returns. Rows are 32 bits wide here (gathered as the low half of
// each 64-bit row), so grids with g > 32 take the scalar span.
#include <immintrin.h>

#include "raycast_internal.h"

namespace hbeo::kernels {
namespace {

using namespace raycast_detail;

constexpr int kLanes = 8;

// cell_index(x, lo, hi) per lane: clamp in float (NaN -> lo), then truncate.
inline __m256i cell_index8(__m256 x, __m256 lo, __m256 hi) {
  return _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(x, lo), hi));
}

// Up to eight rays (n in 1..8) of the span; g <= 32.
void trace8(const Tracer& T, const RayDir& D, const float* p0, const float* p1,
            const float* p2, int n, uint8_t* sil, float* depth) {
  alignas(32) float ob[3][kLanes] = {};
  for (int i = 0; i < n; ++i) {
    ob[0][i] = p0[i];
    ob[1][i] = p1[i];
    ob[2][i] = p2[i];
  }
  const __m256 o[3] = {_mm256_load_ps(ob[0]), _mm256_load_ps(ob[1]), _mm256_load_ps(ob[2])};
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256 active = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(n), lane));

  // Slab test against the occupied box, trace()'s order (tlo starts at -inf).
  __m256 tlo = _mm256_set1_ps(-kInf), thi = _mm256_set1_ps(kInf);
  for (int a = 0; a < 3; ++a) {
    const __m256 lo = _mm256_set1_ps(T.lo[a]), hi = _mm256_set1_ps(T.hi[a]);
    if (D.d[a] == 0.0f) {
      const __m256 out = _mm256_or_ps(_mm256_cmp_ps(o[a], lo, _CMP_LT_OQ),
                                      _mm256_cmp_ps(o[a], hi, _CMP_GT_OQ));
      active = _mm256_andnot_ps(out, active);
      continue;
    }
    const __m256 inv = _mm256_set1_ps(D.inv[a]);
    const __m256 t1 = _mm256_mul_ps(_mm256_sub_ps(lo, o[a]), inv);
    const __m256 t2 = _mm256_mul_ps(_mm256_sub_ps(hi, o[a]), inv);
    tlo = _mm256_max_ps(_mm256_min_ps(t2, t1), tlo);  // maxf(tlo, minf(t1, t2))
    thi = _mm256_min_ps(_mm256_max_ps(t2, t1), thi);  // minf(thi, maxf(t1, t2))
  }
  active = _mm256_and_ps(active, _mm256_cmp_ps(tlo, thi, _CMP_LE_OQ));

  const __m256 d0 = _mm256_set1_ps(D.d[0]), d1 = _mm256_set1_ps(D.d[1]),
               d2 = _mm256_set1_ps(D.d[2]);
  const __m256 inv1 = _mm256_set1_ps(D.inv[1]), inv2 = _mm256_set1_ps(D.inv[2]);
  __m256i iy = cell_index8(_mm256_add_ps(o[1], _mm256_mul_ps(tlo, d1)),
                           _mm256_set1_ps(T.lo[1]), _mm256_set1_ps(T.cell_hi[1]));
  __m256i iz = cell_index8(_mm256_add_ps(o[2], _mm256_mul_ps(tlo, d2)),
                           _mm256_set1_ps(T.lo[2]), _mm256_set1_ps(T.cell_hi[2]));
  const __m256i ey = _mm256_set1_epi32(D.ey), ez = _mm256_set1_epi32(D.ez);
  const __m256i sy = _mm256_set1_epi32(D.sy), sz = _mm256_set1_epi32(D.sz);
  auto next_y = [&](__m256i y) {
    return _mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(y, ey)), o[1]), inv1);
  };
  auto next_z = [&](__m256i z) {
    return _mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(z, ez)), o[2]), inv2);
  };
  __m256 tmy = D.d[1] == 0.0f ? _mm256_set1_ps(kInf) : next_y(iy);
  __m256 tmz = D.d[2] == 0.0f ? _mm256_set1_ps(kInf) : next_z(iz);
  __m256 ta = tlo;

  const __m256 xlo = _mm256_set1_ps(T.lo[0]), xhi = _mm256_set1_ps(T.cell_hi[0]);
  const __m256i g = _mm256_set1_epi32(T.g);
  const __m256i ylo = _mm256_set1_epi32(T.box.lo[1]), yhi = _mm256_set1_epi32(T.box.hi[1]);
  const __m256i zlo = _mm256_set1_epi32(T.box.lo[2]), zhi = _mm256_set1_epi32(T.box.hi[2]);
  const __m256i ones = _mm256_set1_epi32(-1), c31 = _mm256_set1_epi32(31);
  const int* rows = reinterpret_cast<const int*>(T.rows);  // low half of each row

  alignas(32) uint32_t mv[kLanes];
  alignas(32) int iav[kLanes], ibv[kLanes];
  alignas(32) float tav[kLanes];
  uint8_t hit[kLanes] = {};
  float th[kLanes] = {};

  int live = _mm256_movemask_ps(active);
  while (live) {
    const __m256 tb = _mm256_min_ps(thi, _mm256_min_ps(tmz, tmy));
    const __m256i idx = _mm256_add_epi32(_mm256_mullo_epi32(iz, g), iy);
    const __m256i row = _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), rows, idx,
                                                    _mm256_castps_si256(active), 8);
    const __m256 xa = _mm256_add_ps(o[0], _mm256_mul_ps(ta, d0));
    const __m256 xb = _mm256_add_ps(o[0], _mm256_mul_ps(tb, d0));
    const __m256i ia = cell_index8(_mm256_min_ps(xb, xa), xlo, xhi);
    const __m256i ib = cell_index8(_mm256_max_ps(xb, xa), xlo, xhi);
    const __m256i range = _mm256_and_si256(_mm256_srlv_epi32(ones, _mm256_sub_epi32(c31, ib)),
                                           _mm256_sllv_epi32(ones, ia));
    const __m256i m = _mm256_and_si256(row, range);
    const __m256 found = _mm256_andnot_ps(
        _mm256_castsi256_ps(_mm256_cmpeq_epi32(m, _mm256_setzero_si256())), active);
    const int fbits = _mm256_movemask_ps(found);
    if (fbits) {
      if (depth) {
        _mm256_store_si256(reinterpret_cast<__m256i*>(mv), m);
        _mm256_store_si256(reinterpret_cast<__m256i*>(iav), ia);
        _mm256_store_si256(reinterpret_cast<__m256i*>(ibv), ib);
        _mm256_store_ps(tav, ta);
      }
      for (int l = 0; l < kLanes; ++l) {
        if (!((fbits >> l) & 1)) continue;
        hit[l] = 1;
        if (!depth) continue;
        // trace()'s entry of the first occupied voxel of the run.
        float t = tav[l];
        if (D.d[0] > 0.0f) {
          const int x = __builtin_ctz(mv[l]);
          if (x > iav[l]) t = maxf(tav[l], (static_cast<float>(x) - ob[0][l]) * D.inv[0]);
        } else if (D.d[0] < 0.0f) {
          const int x = 31 - __builtin_clz(mv[l]);
          if (x < ibv[l]) t = maxf(tav[l], (static_cast<float>(x + 1) - ob[0][l]) * D.inv[0]);
        }
        th[l] = t;
      }
      active = _mm256_andnot_ps(found, active);
    }
    active = _mm256_andnot_ps(_mm256_cmp_ps(tb, thi, _CMP_GE_OQ), active);
    const __m256 ystep = _mm256_cmp_ps(tmy, tmz, _CMP_LT_OQ);
    const __m256i ys = _mm256_castps_si256(ystep);
    iy = _mm256_add_epi32(iy, _mm256_and_si256(ys, sy));
    iz = _mm256_add_epi32(iz, _mm256_andnot_si256(ys, sz));
    const __m256i out = _mm256_or_si256(
        _mm256_or_si256(_mm256_cmpgt_epi32(ylo, iy), _mm256_cmpgt_epi32(iy, yhi)),
        _mm256_or_si256(_mm256_cmpgt_epi32(zlo, iz), _mm256_cmpgt_epi32(iz, zhi)));
    active = _mm256_andnot_ps(_mm256_castsi256_ps(out), active);
    ta = _mm256_blendv_ps(tmz, tmy, ystep);
    tmy = _mm256_blendv_ps(tmy, next_y(iy), ystep);
    tmz = _mm256_blendv_ps(next_z(iz), tmz, ystep);
    live = _mm256_movemask_ps(active);
  }
  for (int i = 0; i < n; ++i) {
    sil[i] = hit[i];
    if (depth) depth[i] = hit[i] ? th[i] : 0.0f;
  }
}

}  // namespace

void raycast_ortho_span__avx2(const Tracer& T, const RayDir& D, const float* o0,
                              const float* o1, const float* o2, int n, uint8_t* sil,
                              float* depth) {
  if (T.g > 32) {
    ortho_span_scalar(T, D, o0, o1, o2, n, sil, depth);
    return;
  }
  for (int i = 0; i < n; i += kLanes) {
    const int k = n - i < kLanes ? n - i : kLanes;
    trace8(T, D, o0 + i, o1 + i, o2 + i, k, sil + i, depth ? depth + i : nullptr);
  }
}

}  // namespace hbeo::kernels
