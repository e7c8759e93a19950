// The raycaster's walker (raycast.h), shared by the scalar path and its ISA
// variants (raycast__<isa>.cpp): the occupied box, the per-render constants,
// the scalar trace of one ray, and the span kernel that the dispatch table
// picks. Every variant of a span kernel must give the bits of its _scalar
// form.
#pragma once
#include <cstdint>

#include "hbeo/kernels/raycast.h"
#include "raycast_common.h"

namespace hbeo::kernels::raycast_detail {

constexpr float kInf = 3.0e38f;

inline uint64_t bit_range(int lo, int hi) {  // bits lo..hi, 0 <= lo <= hi <= 63
  return (~uint64_t{0} >> (63 - hi)) & (~uint64_t{0} << lo);
}

// clamp(floor(x), lo, hi) for integer-valued lo <= hi >= 0, branch-free: the
// clamp is done in float first (NaN -> lo), so the truncation is a floor and
// never overflows.
inline int cell_index(float x, float lo, float hi) {
  return static_cast<int>(minf(hi, maxf(lo, x)));
}

// Occupied bounding box in voxel indices (inclusive); false when empty.
struct Box {
  int lo[3], hi[3];
};

inline bool occupied_box(const VoxelGrid& grid, Box* b) {
  const int g = grid.g;
  // Per z plane the OR of its rows (is it empty?) and per y the OR over all
  // planes; two loops the compiler vectorises instead of a branch per row.
  uint64_t col[kMaxGrid];
  for (int y = 0; y < g; ++y) col[y] = 0;
  int zlo = g, zhi = -1;
  for (int z = 0; z < g; ++z) {
    const uint64_t* r = grid.rows + z * g;
    uint64_t plane = 0;
    for (int y = 0; y < g; ++y) {
      col[y] |= r[y];
      plane |= r[y];
    }
    if (plane) {
      if (zlo == g) zlo = z;
      zhi = z;
    }
  }
  if (zhi < 0) return false;
  uint64_t any = 0;
  int ylo = g, yhi = -1;
  for (int y = 0; y < g; ++y) {
    if (!col[y]) continue;
    any |= col[y];
    if (ylo == g) ylo = y;
    yhi = y;
  }
  b->lo[0] = __builtin_ctzll(any);
  b->hi[0] = 63 - __builtin_clzll(any);
  b->lo[1] = ylo; b->hi[1] = yhi;
  b->lo[2] = zlo; b->hi[2] = zhi;
  return true;
}

// Per-render constants of the walk.
struct Tracer {
  const uint64_t* rows;
  const uint64_t* bricks;
  int g, gb;
  Box box;
  float lo[3], hi[3];  // box faces, voxel coordinates
  float cell_hi[3];    // last cell index per axis, as float
};

inline void tracer_init(const VoxelGrid& grid, Tracer* T) {
  T->rows = grid.rows;
  T->bricks = grid.brick_rows;
  T->g = grid.g;
  T->gb = grid.g / kBrick;
  for (int a = 0; a < 3; ++a) {
    T->lo[a] = static_cast<float>(T->box.lo[a]);
    T->hi[a] = static_cast<float>(T->box.hi[a] + 1);
    T->cell_hi[a] = static_cast<float>(T->box.hi[a]);
  }
}

// Ray direction constants, computed once per render for parallel rays.
struct RayDir {
  float d[3], inv[3];  // inv = 1/d, 0 where d == 0 (then unused)
  int sy, sz, ey, ez;  // step and "next boundary is the upper face" per axis
  bool any_zero;       // some d == 0: the slab test needs its special case
};

inline void make_dir(const float d[3], RayDir* r) {
  for (int a = 0; a < 3; ++a) {
    r->d[a] = d[a];
    r->inv[a] = d[a] == 0.0f ? 0.0f : 1.0f / d[a];
  }
  r->sy = d[1] > 0.0f ? 1 : -1;
  r->sz = d[2] > 0.0f ? 1 : -1;
  r->ey = d[1] > 0.0f ? 1 : 0;
  r->ez = d[2] > 0.0f ? 1 : 0;
  r->any_zero = d[0] == 0.0f || d[1] == 0.0f || d[2] == 0.0f;
}

// Traces p(t) = o + t d (voxel coordinates) over t in [tlo, +inf).
// Returns true on a hit and the entry parameter of the first occupied voxel.
__attribute__((always_inline)) inline bool trace(const Tracer& T, const float o[3],
                                                const RayDir& D, float tlo,
           float* t_hit) {
  const float* d = D.d;
  const float* inv = D.inv;
  float thi = kInf;
  // Clip to the occupied box (slab test); axes with d == 0 must start inside.
  if (D.any_zero) {
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0.0f) {
        if (o[a] < T.lo[a] || o[a] > T.hi[a]) return false;
        continue;
      }
      const float t1 = (T.lo[a] - o[a]) * inv[a], t2 = (T.hi[a] - o[a]) * inv[a];
      tlo = maxf(tlo, minf(t1, t2));
      thi = minf(thi, maxf(t1, t2));
    }
  } else {
#pragma GCC unroll 3
    for (int a = 0; a < 3; ++a) {
      const float t1 = (T.lo[a] - o[a]) * inv[a], t2 = (T.hi[a] - o[a]) * inv[a];
      tlo = maxf(tlo, minf(t1, t2));
      thi = minf(thi, maxf(t1, t2));
    }
  }
  if (!(tlo <= thi)) return false;

  const int g = T.g;
  int iy = cell_index(o[1] + tlo * d[1], T.lo[1], T.cell_hi[1]);
  int iz = cell_index(o[2] + tlo * d[2], T.lo[2], T.cell_hi[2]);
  const int sy = D.sy, sz = D.sz, ey = D.ey, ez = D.ez;
  // Only called for an axis that steps, i.e. d != 0 there.
  auto next_y = [&](int y) { return (static_cast<float>(y + ey) - o[1]) * inv[1]; };
  auto next_z = [&](int z) { return (static_cast<float>(z + ez) - o[2]) * inv[2]; };
  float tmy = d[1] == 0.0f ? kInf : next_y(iy);
  float tmz = d[2] == 0.0f ? kInf : next_z(iz);
  float ta = tlo;
  const float xlo = T.lo[0], xhi = T.cell_hi[0];
  for (;;) {
    const float tb = minf(minf(tmy, tmz), thi);
    const uint64_t row = T.rows[iz * g + iy];
    if (row) {
      const float xa = o[0] + ta * d[0];
      const float xb = o[0] + tb * d[0];
      const int ia = cell_index(minf(xa, xb), xlo, xhi);
      const int ib = cell_index(maxf(xa, xb), xlo, xhi);
      const uint64_t m = row & bit_range(ia, ib);
      if (m) {
        float t = ta;
        if (d[0] > 0.0f) {
          const int x = __builtin_ctzll(m);
          if (x > ia) t = maxf(ta, (static_cast<float>(x) - o[0]) * inv[0]);
        } else if (d[0] < 0.0f) {
          const int x = 63 - __builtin_clzll(m);
          if (x < ib) t = maxf(ta, (static_cast<float>(x + 1) - o[0]) * inv[0]);
        }
        *t_hit = t;
        return true;
      }
    }
    if (tb >= thi) return false;
    if (tmy < tmz) {
      iy += sy;
      if (iy < T.box.lo[1] || iy > T.box.hi[1]) return false;
      ta = tmy;
      tmy = next_y(iy);
    } else {
      iz += sz;
      if (iz < T.box.lo[2] || iz > T.box.hi[2]) return false;
      ta = tmz;
      tmz = next_z(iz);
    }
  }
}

// One row of parallel (orthographic) rays: ray i starts at (o0[i], o1[i],
// o2[i]) (voxel coordinates) with direction D, over t in (-inf, +inf).
// sil[i] = 1 on a hit, else 0; depth (may be null) = the hit's t, else 0.
using OrthoSpanFn = void (*)(const Tracer& T, const RayDir& D, const float* o0,
                             const float* o1, const float* o2, int n,
                             uint8_t* sil, float* depth);

// The scalar span: trace() per ray, in order (the reference of the variants).
void ortho_span_scalar(const Tracer& T, const RayDir& D, const float* o0,
                       const float* o1, const float* o2, int n, uint8_t* sil,
                       float* depth);

// Rays of a pinhole render from one camera centre o (voxel coordinates): the
// ray of (a, b) = ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy) has direction
// (R_col0 a + R_col1 b + R_col2) / scale * g, so its parameter is z_cam.
struct PinholeRays {
  float o[3];
  float R[9];
  float is, gf;  // 1 / scale, g
};

inline void pinhole_dir(const PinholeRays& P, float a, float b, float d[3]) {
  for (int k = 0; k < 3; ++k) d[k] = (P.R[k] * a + P.R[3 + k] * b + P.R[6 + k]) * P.is * P.gf;
}

// One row of pinhole rays: ray i has a = a[i] and the row's b, traced over
// t in [0, +inf). sil[i] = 1 on a hit, else 0; depth (may be null) = the
// hit's t (z_cam), else 0.
using PinholeSpanFn = void (*)(const Tracer& T, const PinholeRays& P, const float* a, float b,
                               int n, uint8_t* sil, float* depth);

// The scalar span: pinhole_dir, make_dir and trace() per ray, in order.
void pinhole_span_scalar(const Tracer& T, const PinholeRays& P, const float* a, float b, int n,
                         uint8_t* sil, float* depth);

// The orthographic fitted render's fit, the grid's occupied box and the
// least camera z of the occupied voxels (their nearest corner along R's
// third row), without the image: raycast_ortho_fitted's checks and statuses.
Status ortho_fit_near(const VoxelGrid& grid, const float R[9], int size, float margin,
                      OrthoFit* fit, Box* box, float* z_near);

// The pinhole projection of the occupied voxels, for the fitted perspective
// render (raycast_pinhole_fitted): the bounds of u = X / Z and v = Y / Z and
// the least Z over the eight corners of each occupied (y, z) row's hull box,
// [x0, x1 + 1] x [y, y + 1] x [z, z + 1] in voxel index coordinates (x0, x1
// the row's first and last occupied voxel). Their convex hull is the voxels',
// so these are the bounds of the voxels' projection when every Z > 0. The
// camera point of corner (i, j, k) is, for each camera axis a,
// qx[a][i] + (qy[a][j] + qz[a][k]): the tables hold the products of R with
// the corner coordinates (and t folded into qz), so every variant adds the
// same floats in the same order; u and v are X and Y times 1 / Z.
struct CornerTables {
  float qx[3][kMaxGrid + 1], qy[3][kMaxGrid + 1], qz[3][kMaxGrid + 1];
};
struct ProjectedBox {
  float umin, umax, vmin, vmax, zmin;  // -0 returned as +0
};
using ProjectedBoxFn = void (*)(const VoxelGrid& grid, const Box& box, const CornerTables& Q,
                                ProjectedBox* out);

// The scalar form: rows in order, corners in order (the reference).
void projected_box_scalar(const VoxelGrid& grid, const Box& box, const CornerTables& Q,
                          ProjectedBox* out);

// raycast_pinhole given the grid's occupied box and the bounds {umin, umax,
// vmin, vmax} of the voxels' projection in pixels (every voxel in front of
// the camera): only the pixels within them (and a pixel or two of slack) are
// traced. reference: the scalar span, else the dispatched one.
Status pinhole_render_hull(const VoxelGrid& grid, const float R[9], const float t[3],
                           float scale, const Intrinsics& K, int width, int height, float* depth,
                           uint8_t* silhouette, const Box& occ, const float hull[4],
                           bool reference);

}  // namespace hbeo::kernels::raycast_detail

namespace hbeo::kernels {
// Dispatching entry (dispatch.cpp) and the variants this build has.
void raycast_ortho_span(const raycast_detail::Tracer& T, const raycast_detail::RayDir& D,
                        const float* o0, const float* o1, const float* o2, int n,
                        uint8_t* sil, float* depth);
void raycast_ortho_span__avx2(const raycast_detail::Tracer& T, const raycast_detail::RayDir& D,
                              const float* o0, const float* o1, const float* o2, int n,
                              uint8_t* sil, float* depth);
void raycast_projected_box(const VoxelGrid& grid, const raycast_detail::Box& box,
                           const raycast_detail::CornerTables& Q,
                           raycast_detail::ProjectedBox* out);
void raycast_projected_box__avx2(const VoxelGrid& grid, const raycast_detail::Box& box,
                                 const raycast_detail::CornerTables& Q,
                                 raycast_detail::ProjectedBox* out);
void raycast_pinhole_span(const raycast_detail::Tracer& T, const raycast_detail::PinholeRays& P,
                          const float* a, float b, int n, uint8_t* sil, float* depth);
void raycast_pinhole_span__avx2(const raycast_detail::Tracer& T,
                                const raycast_detail::PinholeRays& P, const float* a, float b,
                                int n, uint8_t* sil, float* depth);
}  // namespace hbeo::kernels
