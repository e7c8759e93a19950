// AVX2 spans of the raycaster (raycast_internal.h): eight rays at a time,
// each lane running trace() step for step (the same float ops in the same
// order, mul and add two roundings, no FMA), the walk of a lane ending where
// the scalar one returns. Rows are 32 bits wide here (gathered as the low
// half of each 64-bit row), so grids with g > 32 take the scalar spans.
// walk8: a direction and an origin per lane; parallel rays (the orthographic
// spans) broadcast one direction (ortho_lanes), the pinhole span gives each
// lane its own.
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

// Eight rays with a direction and an origin each (lanes past n inactive).
struct Lanes {
  __m256 o[3], d[3], inv[3];
  __m256 zero[3];           // d == 0 on that axis
  __m256i sy, sz, ey, ez;   // make_dir's steps and upper-face flags
  __m256 active;
};

// make_dir per lane: inv = 1/d (0 where d == 0), steps by the sign of d.
inline void lanes_dir(const __m256 d[3], Lanes* L) {
  const __m256 z = _mm256_setzero_ps();
  for (int a = 0; a < 3; ++a) {
    L->d[a] = d[a];
    L->zero[a] = _mm256_cmp_ps(d[a], z, _CMP_EQ_OQ);
    L->inv[a] = _mm256_andnot_ps(L->zero[a], _mm256_div_ps(_mm256_set1_ps(1.0f), d[a]));
  }
  const __m256i py = _mm256_castps_si256(_mm256_cmp_ps(d[1], z, _CMP_GT_OQ));
  const __m256i pz = _mm256_castps_si256(_mm256_cmp_ps(d[2], z, _CMP_GT_OQ));
  const __m256i two = _mm256_set1_epi32(2), one = _mm256_set1_epi32(1);
  L->sy = _mm256_sub_epi32(_mm256_and_si256(py, two), one);  // d > 0 ? 1 : -1
  L->sz = _mm256_sub_epi32(_mm256_and_si256(pz, two), one);
  L->ey = _mm256_and_si256(py, one);                        // d > 0 ? 1 : 0
  L->ez = _mm256_and_si256(pz, one);
}

// The exponent of each lane's power of two p (p = 2^k, k in 0..31): k.
inline __m256i log2_pow2(__m256i p) {
  const __m256i bits = _mm256_castps_si256(_mm256_cvtepi32_ps(p));  // 2^31: -2^31, same exponent
  return _mm256_sub_epi32(_mm256_and_si256(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(0xFF)),
                          _mm256_set1_epi32(127));
}

// trace()'s entry of the first occupied voxel of the run m (nonzero in the
// lanes used), per lane: d0 > 0: x = ctz(m), t = x > ia ? maxf(ta, (x - o0)
// inv0) : ta; d0 < 0: x = 31 - clz(m), t = x < ib ? maxf(ta, (x + 1 - o0)
// inv0) : ta; else ta.
inline __m256 hit_t8(__m256i m, __m256i ia, __m256i ib, __m256 ta, __m256 o0, __m256 d0,
                     __m256 inv0) {
  const __m256i low = _mm256_and_si256(m, _mm256_sub_epi32(_mm256_setzero_si256(), m));
  const __m256i xl = log2_pow2(low);
  __m256i s = m;  // smear the highest set bit down, then keep it alone
  s = _mm256_or_si256(s, _mm256_srli_epi32(s, 1));
  s = _mm256_or_si256(s, _mm256_srli_epi32(s, 2));
  s = _mm256_or_si256(s, _mm256_srli_epi32(s, 4));
  s = _mm256_or_si256(s, _mm256_srli_epi32(s, 8));
  s = _mm256_or_si256(s, _mm256_srli_epi32(s, 16));
  const __m256i xh = log2_pow2(_mm256_andnot_si256(_mm256_srli_epi32(s, 1), s));
  const __m256 tl = _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(xl), o0), inv0), ta);
  const __m256 th = _mm256_max_ps(
      _mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(xh, _mm256_set1_epi32(1))), o0),
                    inv0),
      ta);
  const __m256 z = _mm256_setzero_ps();
  const __m256 use_l = _mm256_and_ps(_mm256_cmp_ps(d0, z, _CMP_GT_OQ),
                                     _mm256_castsi256_ps(_mm256_cmpgt_epi32(xl, ia)));
  const __m256 use_h = _mm256_and_ps(_mm256_cmp_ps(d0, z, _CMP_LT_OQ),
                                     _mm256_castsi256_ps(_mm256_cmpgt_epi32(ib, xh)));
  return _mm256_blendv_ps(_mm256_blendv_ps(ta, tl, use_l), th, use_h);
}

// The Tracer's constants as vectors, once per span (not per packet).
struct WalkConsts {
  __m256 lo[3], hi[3];          // box faces
  __m256 cell_hi1, cell_hi2;    // last cell index, y and z
  __m256 xlo, xhi;              // x cell clamp
  __m256i g, ylo, yhi, zlo, zhi;
  const int* rows;              // low half of each row
};

inline void walk_consts(const Tracer& T, WalkConsts* C) {
  for (int a = 0; a < 3; ++a) {
    C->lo[a] = _mm256_set1_ps(T.lo[a]);
    C->hi[a] = _mm256_set1_ps(T.hi[a]);
  }
  C->cell_hi1 = _mm256_set1_ps(T.cell_hi[1]);
  C->cell_hi2 = _mm256_set1_ps(T.cell_hi[2]);
  C->xlo = _mm256_set1_ps(T.lo[0]);
  C->xhi = _mm256_set1_ps(T.cell_hi[0]);
  C->g = _mm256_set1_epi32(T.g);
  C->ylo = _mm256_set1_epi32(T.box.lo[1]);
  C->yhi = _mm256_set1_epi32(T.box.hi[1]);
  C->zlo = _mm256_set1_epi32(T.box.lo[2]);
  C->zhi = _mm256_set1_epi32(T.box.hi[2]);
  C->rows = reinterpret_cast<const int*>(T.rows);
}

// trace() of each active lane over t in [tlo, +inf): *hit all-ones in the
// lanes that hit and, with want_t, *th their t (both start zero).
inline void walk8(const WalkConsts& C, const Lanes& L, __m256 tlo, bool want_t, __m256* hit,
                  __m256* th) {
  __m256 active = L.active;
  const __m256* o = L.o;
  __m256 thi = _mm256_set1_ps(kInf);
  // Slab test against the occupied box, trace()'s order; an axis with d == 0
  // keeps the interval and needs the origin inside.
  for (int a = 0; a < 3; ++a) {
    const __m256 lo = C.lo[a], hi = C.hi[a];
    const __m256 out = _mm256_or_ps(_mm256_cmp_ps(o[a], lo, _CMP_LT_OQ),
                                    _mm256_cmp_ps(o[a], hi, _CMP_GT_OQ));
    active = _mm256_andnot_ps(_mm256_and_ps(L.zero[a], out), active);
    const __m256 t1 = _mm256_mul_ps(_mm256_sub_ps(lo, o[a]), L.inv[a]);
    const __m256 t2 = _mm256_mul_ps(_mm256_sub_ps(hi, o[a]), L.inv[a]);
    tlo = _mm256_blendv_ps(_mm256_max_ps(_mm256_min_ps(t2, t1), tlo), tlo, L.zero[a]);
    thi = _mm256_blendv_ps(_mm256_min_ps(_mm256_max_ps(t2, t1), thi), thi, L.zero[a]);
  }
  active = _mm256_and_ps(active, _mm256_cmp_ps(tlo, thi, _CMP_LE_OQ));
  int live = _mm256_movemask_ps(active);
  if (!live) {  // every lane misses the box: no walk
    *hit = _mm256_setzero_ps();
    *th = _mm256_setzero_ps();
    return;
  }

  const __m256 d0 = L.d[0], d1 = L.d[1], d2 = L.d[2];
  const __m256 inv1 = L.inv[1], inv2 = L.inv[2];
  __m256i iy = cell_index8(_mm256_add_ps(o[1], _mm256_mul_ps(tlo, d1)), C.lo[1], C.cell_hi1);
  __m256i iz = cell_index8(_mm256_add_ps(o[2], _mm256_mul_ps(tlo, d2)), C.lo[2], C.cell_hi2);
  const __m256i ey = L.ey, ez = L.ez, sy = L.sy, sz = L.sz;
  auto next_y = [&](__m256i y) {
    return _mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(y, ey)), o[1]), inv1);
  };
  auto next_z = [&](__m256i z) {
    return _mm256_mul_ps(_mm256_sub_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(z, ez)), o[2]), inv2);
  };
  const __m256 inf = _mm256_set1_ps(kInf);
  __m256 tmy = _mm256_blendv_ps(next_y(iy), inf, L.zero[1]);
  __m256 tmz = _mm256_blendv_ps(next_z(iz), inf, L.zero[2]);
  __m256 ta = tlo;

  const __m256 xlo = C.xlo, xhi = C.xhi;
  const __m256i g = C.g;
  const __m256i ylo = C.ylo, yhi = C.yhi;
  const __m256i zlo = C.zlo, zhi = C.zhi;
  const __m256i ones = _mm256_set1_epi32(-1), c31 = _mm256_set1_epi32(31);
  const int* rows = C.rows;  // low half of each row

  __m256 hits = _mm256_setzero_ps(), ths = _mm256_setzero_ps();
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
      hits = _mm256_or_ps(hits, found);
      if (want_t) ths = _mm256_blendv_ps(ths, hit_t8(m, ia, ib, ta, o[0], d0, L.inv[0]), found);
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
  *hit = hits;
  *th = ths;
}

inline __m256 active_lanes(int n) {
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(n), lane));
}

// Eight floats from p, or the first n (1..7) and zeros.
inline __m256 load_n(const float* p, int n) {
  if (n == kLanes) return _mm256_loadu_ps(p);
  alignas(32) float b[kLanes] = {};
  for (int i = 0; i < n; ++i) b[i] = p[i];
  return _mm256_load_ps(b);
}

// sil[i] = 1 / 0 and depth[i] = t / 0 (depth may be null) for the n lanes.
inline void store_hits(__m256 hit, __m256 th, int n, uint8_t* sil, float* depth) {
  const __m256i one = _mm256_and_si256(_mm256_castps_si256(hit), _mm256_set1_epi32(1));
  const __m128i w = _mm_packs_epi32(_mm256_castsi256_si128(one), _mm256_extracti128_si256(one, 1));
  const __m128i b = _mm_packus_epi16(w, w);
  const __m256 t = _mm256_and_ps(hit, th);  // 0 where no hit
  if (n == kLanes) {
    _mm_storel_epi64(reinterpret_cast<__m128i*>(sil), b);
    if (depth) _mm256_storeu_ps(depth, t);
    return;
  }
  alignas(16) uint8_t sb[16];
  alignas(32) float tv[kLanes];
  _mm_store_si128(reinterpret_cast<__m128i*>(sb), b);
  _mm256_store_ps(tv, t);
  for (int i = 0; i < n; ++i) {
    sil[i] = sb[i];
    if (depth) depth[i] = tv[i];
  }
}

// Up to eight pinhole rays (n in 1..8) of a row; g <= 32. rb[k] = R_{3+k} b.
inline void pinhole8(const WalkConsts& C, const PinholeRays& P, const float* a, const float rb[3],
                     int n, uint8_t* sil, float* depth) {
  const __m256 av = load_n(a, n);
  // pinhole_dir per lane: ((R_k a + R_{3+k} b) + R_{6+k}) / scale * g.
  const __m256 is = _mm256_set1_ps(P.is), gf = _mm256_set1_ps(P.gf);
  __m256 d[3];
  for (int k = 0; k < 3; ++k) {
    const __m256 s = _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(P.R[k]), av), _mm256_set1_ps(rb[k]));
    d[k] = _mm256_mul_ps(_mm256_mul_ps(_mm256_add_ps(s, _mm256_set1_ps(P.R[6 + k])), is), gf);
  }
  Lanes L;
  for (int k = 0; k < 3; ++k) L.o[k] = _mm256_set1_ps(P.o[k]);
  lanes_dir(d, &L);
  L.active = active_lanes(n);
  __m256 hit, th;
  walk8(C, L, _mm256_setzero_ps(), depth != nullptr, &hit, &th);
  store_hits(hit, th, n, sil, depth);
}

}  // namespace

void raycast_pinhole_span__avx2(const Tracer& T, const PinholeRays& P, const float* a, float b,
                                int n, uint8_t* sil, float* depth) {
  if (T.g > 32) {
    pinhole_span_scalar(T, P, a, b, n, sil, depth);
    return;
  }
  const float rb[3] = {P.R[3] * b, P.R[4] * b, P.R[5] * b};
  WalkConsts C;
  walk_consts(T, &C);
  for (int i = 0; i < n; i += kLanes) {
    const int k = n - i < kLanes ? n - i : kLanes;
    pinhole8(C, P, a + i, rb, k, sil + i, depth ? depth + i : nullptr);
  }
}

namespace {

// Parallel rays: every lane D's direction.
Lanes ortho_lanes(const RayDir& D) {
  Lanes L;
  __m256 d[3];
  for (int k = 0; k < 3; ++k) d[k] = _mm256_set1_ps(D.d[k]);
  lanes_dir(d, &L);
  return L;
}

// The origins of rays i .. i + k - 1 (k in 1..8), the other lanes inactive.
void load_origins(const float* o0, const float* o1, const float* o2, int i, int k, Lanes* L) {
  L->o[0] = load_n(o0 + i, k);
  L->o[1] = load_n(o1 + i, k);
  L->o[2] = load_n(o2 + i, k);
  L->active = active_lanes(k);
}

}  // namespace

// trace() from t = -inf (the origins lie on the camera plane).
void raycast_ortho_span__avx2(const Tracer& T, const RayDir& D, const float* o0,
                              const float* o1, const float* o2, int n, uint8_t* sil,
                              float* depth) {
  if (T.g > 32) {
    ortho_span_scalar(T, D, o0, o1, o2, n, sil, depth);
    return;
  }
  Lanes L = ortho_lanes(D);
  WalkConsts C;
  walk_consts(T, &C);
  for (int i = 0; i < n; i += kLanes) {
    const int k = n - i < kLanes ? n - i : kLanes;
    load_origins(o0, o1, o2, i, k, &L);
    __m256 hit, th;
    walk8(C, L, _mm256_set1_ps(-kInf), depth != nullptr, &hit, &th);
    store_hits(hit, th, k, sil + i, depth ? depth + i : nullptr);
  }
}

}  // namespace hbeo::kernels

namespace hbeo::kernels {

// projected_box_scalar with the eight corners of a row in the eight lanes:
// lane c is corner (c & 1 ? x1 + 1 : x0, y + (c >> 1 & 1), z + (c >> 2)).
void raycast_projected_box__avx2(const VoxelGrid& grid, const Box& box, const CornerTables& Q,
                                 ProjectedBox* out) {
  const int g = grid.g;
  const __m256 one = _mm256_set1_ps(1.0f);
  __m256 umin = _mm256_set1_ps(kInf), umax = _mm256_set1_ps(-kInf);
  __m256 vmin = umin, vmax = umax, zmin = umin;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z) {
    __m256 wz[3];  // qz of z in lanes 0-3, of z + 1 in lanes 4-7
    for (int a = 0; a < 3; ++a)
      wz[a] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_set1_ps(Q.qz[a][z])),
                                   _mm_set1_ps(Q.qz[a][z + 1]), 1);
    const uint64_t* rows = grid.rows + z * g;
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      const uint64_t r = rows[y];
      if (!r) continue;
      const int x0 = __builtin_ctzll(r), x1 = 64 - __builtin_clzll(r);
      __m256 p[3];
      for (int a = 0; a < 3; ++a) {
        const float qy0 = Q.qy[a][y], qy1 = Q.qy[a][y + 1];
        const __m128 wy = _mm_setr_ps(qy0, qy0, qy1, qy1);
        const __m256 wyz = _mm256_add_ps(_mm256_insertf128_ps(_mm256_castps128_ps256(wy), wy, 1), wz[a]);
        const __m128 qx = _mm_setr_ps(Q.qx[a][x0], Q.qx[a][x1], Q.qx[a][x0], Q.qx[a][x1]);
        p[a] = _mm256_add_ps(_mm256_insertf128_ps(_mm256_castps128_ps256(qx), qx, 1), wyz);
      }
      const __m256 iz = _mm256_div_ps(one, p[2]);
      const __m256 u = _mm256_mul_ps(p[0], iz), v = _mm256_mul_ps(p[1], iz);
      umin = _mm256_min_ps(umin, u);
      umax = _mm256_max_ps(umax, u);
      vmin = _mm256_min_ps(vmin, v);
      vmax = _mm256_max_ps(vmax, v);
      zmin = _mm256_min_ps(zmin, p[2]);
    }
  }
  auto hred = [](__m256 v, bool is_min) {
    alignas(32) float b[8];
    _mm256_store_ps(b, v);
    float m = b[0];
    for (int i = 1; i < 8; ++i) m = is_min ? minf(m, b[i]) : maxf(m, b[i]);
    return m + 0.0f;
  };
  out->umin = hred(umin, true);
  out->umax = hred(umax, false);
  out->vmin = hred(vmin, true);
  out->vmax = hred(vmax, false);
  out->zmin = hred(zmin, true);
}

}  // namespace hbeo::kernels
