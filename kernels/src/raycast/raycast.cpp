// Voxel raycaster (raycast.h). Each ray is traced as a 2-D Amanatides–Woo walk
// over the (y, z) rows of the grid, clipped to the occupied bounding box;
// inside a row cell the ray's x span becomes a bit range, so one AND tests a
// whole run of voxels and the first hit is a count-trailing/leading-zeros.
// Empty 4x4 brick columns are skipped with the brick level. Plain scalar float
// ops in a fixed order: the same bits on every build.
#include <cstring>

#include "hbeo/kernels/raycast.h"
#include "raycast_common.h"

namespace hbeo::kernels {
namespace {

using namespace raycast_detail;

constexpr float kInf = 3.0e38f;
constexpr float kMaxMargin = 16.0f;  // keeps every crop coordinate bounded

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

bool occupied_box(const VoxelGrid& grid, Box* b) {
  const int g = grid.g;
  uint64_t any = 0;
  int ylo = g, yhi = -1, zlo = g, zhi = -1;
  for (int z = 0; z < g; ++z) {
    for (int y = 0; y < g; ++y) {
      const uint64_t r = grid.rows[z * g + y];
      if (!r) continue;
      any |= r;
      if (y < ylo) ylo = y;
      if (y > yhi) yhi = y;
      if (z < zlo) zlo = z;
      if (z > zhi) zhi = z;
    }
  }
  if (!any) return false;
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

void tracer_init(const VoxelGrid& grid, Tracer* T) {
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

void clear_grid(VoxelGrid* out, int g) {
  out->g = g;
  out->occupied = 0;
  std::memset(out->rows, 0, sizeof(out->rows));
  std::memset(out->brick_rows, 0, sizeof(out->brick_rows));
}

// Fills the grid from one occupancy test per voxel (x fastest), with the
// brick level and the count.
template <class Occupied>
void fill_grid(int g, Occupied occupied, VoxelGrid* out) {
  clear_grid(out, g);
  const int gb = g / kBrick;
  int count = 0;
  for (int z = 0; z < g; ++z) {
    for (int y = 0; y < g; ++y) {
      const size_t row = static_cast<size_t>(z) * g + y;
      uint64_t r = 0;
      for (int x = 0; x < g; ++x)
        if (occupied(row * g + x)) r |= uint64_t{1} << x;
      out->rows[z * g + y] = r;
      count += __builtin_popcountll(r);
      uint64_t br = 0;
      for (int bx = 0; bx < gb; ++bx)
        if ((r >> (bx * kBrick)) & 0xFu) br |= uint64_t{1} << bx;
      out->brick_rows[(z / kBrick) * gb + y / kBrick] |= br;
    }
  }
  out->occupied = count;
}

}  // namespace

Status voxel_grid_build_u8(const uint8_t* occ, int g, VoxelGrid* out) {
  if (!occ || !out) return Status::kInvalidArgument;
  if (g < kBrick || g % kBrick != 0) return Status::kInvalidArgument;
  if (g > kMaxGrid) return Status::kSizeTooLarge;
  fill_grid(g, [occ](size_t i) { return occ[i] != 0; }, out);
  return Status::kOk;
}

Status voxel_grid_build_f32(const float* values, int g, float threshold,
                            VoxelGrid* out) {
  if (!values || !out) return Status::kInvalidArgument;
  if (g < kBrick || g % kBrick != 0) return Status::kInvalidArgument;
  if (g > kMaxGrid) return Status::kSizeTooLarge;
  if (!finitef(threshold)) return Status::kInvalidArgument;
  fill_grid(g, [values, threshold](size_t i) { return values[i] > threshold; }, out);  // NaN: empty
  return Status::kOk;
}

Status raycast_ortho_fitted(const VoxelGrid& grid, const float R[9], int size,
                            float margin, float* depth, uint8_t* silhouette,
                            OrthoFit* fit) {
  if (!R || !silhouette || !grid_valid(grid)) return Status::kInvalidArgument;
  if (size <= 0 || !finitef(margin) || margin < 0.0f || margin > kMaxMargin ||
      !rotation_finite(R))
    return Status::kInvalidArgument;
  if (size > kRaycastMaxCrop) return Status::kSizeTooLarge;
  Tracer T;
  if (!occupied_box(grid, &T.box)) return Status::kEmptyMask;
  tracer_init(grid, &T);
  const int g = grid.g;
  const float h = 1.0f / static_cast<float>(g);

  // Projected box: a row's projection is monotone in x, so its extremes sit
  // at the row's first and last occupied voxel.
  float xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
  for (int z = T.box.lo[2]; z <= T.box.hi[2]; ++z) {
    const float cz = voxel_centre(z, g);
    for (int y = T.box.lo[1]; y <= T.box.hi[1]; ++y) {
      const uint64_t r = grid.rows[z * g + y];
      if (!r) continue;
      const float cy = voxel_centre(y, g);
      const float c0 = voxel_centre(__builtin_ctzll(r), g);
      const float c1 = voxel_centre(63 - __builtin_clzll(r), g);
      const float px0 = project_row(R, c0, cy, cz), px1 = project_row(R, c1, cy, cz);
      const float py0 = project_row(R + 3, c0, cy, cz), py1 = project_row(R + 3, c1, cy, cz);
      xmin = minf(xmin, minf(px0, px1));
      xmax = maxf(xmax, maxf(px0, px1));
      ymin = minf(ymin, minf(py0, py1));
      ymax = maxf(ymax, maxf(py0, py1));
    }
  }
  const float ex = cube_half_extent(R, h), ey = cube_half_extent(R + 3, h);
  OrthoFit f;
  fit_from_box(xmin - ex, xmax + ex, ymin - ey, ymax + ey, margin, &f);
  if (fit) *fit = f;

  // Ray of pixel (u, v): o_obj = x R_row0 + y R_row1 (R^T of a camera point
  // on z = 0), direction R_row2; voxel coords p_v = (p_obj + 0.5) g.
  const float gf = static_cast<float>(g);
  const float dv[3] = {R[6] * gf, R[7] * gf, R[8] * gf};
  RayDir D;
  make_dir(dv, &D);
  // Pixels outside the projected box (the margin) cannot hit: not traced.
  const float bx0 = xmin - ex, bx1 = xmax + ex, by0 = ymin - ey, by1 = ymax + ey;
  float ux[kRaycastMaxCrop][3];
  int u_lo = size, u_hi = -1;
  for (int u = 0; u < size; ++u) {
    const float x = crop_coord(f, 0, u, size);
    ux[u][0] = x * R[0]; ux[u][1] = x * R[1]; ux[u][2] = x * R[2];
    if (x >= bx0 && x <= bx1) {
      if (u < u_lo) u_lo = u;
      u_hi = u;
    }
  }
  std::memset(silhouette, 0, static_cast<size_t>(size) * size);
  if (depth)
    for (int i = 0; i < size * size; ++i) depth[i] = 0.0f;
  for (int v = 0; v < size; ++v) {
    const float y = crop_coord(f, 1, v, size);
    if (!(y >= by0 && y <= by1)) continue;
    const float vy[3] = {y * R[3], y * R[4], y * R[5]};
    uint8_t* srow = silhouette + static_cast<size_t>(v) * size;
    float* drow = depth ? depth + static_cast<size_t>(v) * size : nullptr;
    for (int u = u_lo; u <= u_hi; ++u) {
      const float o[3] = {(ux[u][0] + vy[0] + 0.5f) * gf,
                          (ux[u][1] + vy[1] + 0.5f) * gf,
                          (ux[u][2] + vy[2] + 0.5f) * gf};
      float t = 0.0f;
      const bool hit = trace(T, o, D, -kInf, &t);
      srow[u] = hit ? 1 : 0;
      if (drow) drow[u] = hit ? t : 0.0f;
    }
  }
  return Status::kOk;
}

Status raycast_pinhole(const VoxelGrid& grid, const float R[9],
                       const float t[3], float scale, const Intrinsics& K,
                       int width, int height, float* depth,
                       uint8_t* silhouette) {
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, silhouette);
  if (args != Status::kOk) return args;
  Tracer T;
  const bool any = occupied_box(grid, &T.box);
  if (any) tracer_init(grid, &T);
  const size_t n = static_cast<size_t>(width) * height;
  if (!any) {  // an empty grid renders as an empty image, not an error
    std::memset(silhouette, 0, n);
    if (depth)
      for (size_t i = 0; i < n; ++i) depth[i] = 0.0f;
    return Status::kOk;
  }
  const float gf = static_cast<float>(grid.g);
  const float is = 1.0f / scale;
  // p_obj(l) = R^T (l (a, b, 1) - t) / scale; the parameter l is z_cam.
  float o[3];
  for (int a = 0; a < 3; ++a) {
    const float rt = R[a] * t[0] + R[3 + a] * t[1] + R[6 + a] * t[2];
    o[a] = (-rt * is + 0.5f) * gf;
  }
  std::memset(silhouette, 0, n);
  if (depth)
    for (size_t i = 0; i < n; ++i) depth[i] = 0.0f;
  // Only pixels inside the projection of the occupied box (one pixel of
  // slack) can hit; when a corner is not in front of the camera, trace all.
  int u0 = 0, u1 = width - 1, v0 = 0, v1 = height - 1;
  {
    float umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
    bool front = true;
    for (int c = 0; c < 8 && front; ++c) {
      const float p[3] = {(T.box.lo[0] + ((c & 1) ? T.box.hi[0] + 1 - T.box.lo[0] : 0)) / gf - 0.5f,
                          (T.box.lo[1] + ((c & 2) ? T.box.hi[1] + 1 - T.box.lo[1] : 0)) / gf - 0.5f,
                          (T.box.lo[2] + ((c & 4) ? T.box.hi[2] + 1 - T.box.lo[2] : 0)) / gf - 0.5f};
      float q[3];
      for (int r = 0; r < 3; ++r)
        q[r] = (R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2]) * scale + t[r];
      if (!(q[2] > 1e-3f * scale)) {
        front = false;
        break;
      }
      const float pu = K.fx * q[0] / q[2] + K.cx, pv = K.fy * q[1] / q[2] + K.cy;
      umin = minf(umin, pu); umax = maxf(umax, pu);
      vmin = minf(vmin, pv); vmax = maxf(vmax, pv);
    }
    if (front) {
      const float wf = static_cast<float>(width), hf = static_cast<float>(height);
      // Clamped in float first, so the casts cannot overflow.
      u0 = static_cast<int>(maxf(-2.0f, minf(wf + 2.0f, umin)) + 2.0f) - 4;
      u1 = static_cast<int>(maxf(-2.0f, minf(wf + 2.0f, umax)) + 2.0f) - 1;
      v0 = static_cast<int>(maxf(-2.0f, minf(hf + 2.0f, vmin)) + 2.0f) - 4;
      v1 = static_cast<int>(maxf(-2.0f, minf(hf + 2.0f, vmax)) + 2.0f) - 1;
      if (u0 < 0) u0 = 0;
      if (v0 < 0) v0 = 0;
      if (u1 > width - 1) u1 = width - 1;
      if (v1 > height - 1) v1 = height - 1;
    }
  }
  float col_a[kRaycastMaxDim];
  for (int u = u0; u <= u1; ++u) col_a[u] = (static_cast<float>(u) + 0.5f - K.cx) / K.fx;
  for (int v = v0; v <= v1; ++v) {
    const float b = (static_cast<float>(v) + 0.5f - K.cy) / K.fy;
    uint8_t* srow = silhouette + static_cast<size_t>(v) * width;
    float* drow = depth ? depth + static_cast<size_t>(v) * width : nullptr;
    for (int u = u0; u <= u1; ++u) {
      const float a = col_a[u];
      float d[3];
      for (int k = 0; k < 3; ++k)
        d[k] = (R[k] * a + R[3 + k] * b + R[6 + k]) * is * gf;
      RayDir D;
      make_dir(d, &D);
      float th = 0.0f;
      if (trace(T, o, D, 0.0f, &th)) {
        srow[u] = 1;
        if (drow) drow[u] = th;
      }
    }
  }
  return Status::kOk;
}

}  // namespace hbeo::kernels
