// Voxel raycaster (raycast.h). Each ray is traced as a 2-D Amanatides–Woo walk
// over the (y, z) rows of the grid, clipped to the occupied bounding box;
// inside a row cell the ray's x span becomes a bit range, so one AND tests a
// whole run of voxels and the first hit is a count-trailing/leading-zeros.
// Empty 4x4 brick columns are skipped with the brick level. Plain scalar float
// ops in a fixed order: the same bits on every build.
#include <cstring>

#include "hbeo/kernels/raycast.h"
#include "raycast_internal.h"

namespace hbeo::kernels {
namespace {

using namespace raycast_detail;

constexpr float kMaxMargin = 16.0f;  // keeps every crop coordinate bounded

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

namespace raycast_detail {

void ortho_span_scalar(const Tracer& T, const RayDir& D, const float* o0,
                       const float* o1, const float* o2, int n, uint8_t* sil,
                       float* depth) {
  for (int i = 0; i < n; ++i) {
    const float o[3] = {o0[i], o1[i], o2[i]};
    float t = 0.0f;
    const bool hit = trace(T, o, D, -kInf, &t);
    sil[i] = hit ? 1 : 0;
    if (depth) depth[i] = hit ? t : 0.0f;
  }
}

}  // namespace raycast_detail

namespace {

// raycast_ortho_fitted with the span kernel given: the setup (box, fit, the
// rays' origins) is one code for every variant, so only the walk differs.
Status ortho_fitted(const VoxelGrid& grid, const float R[9], int size, float margin,
                    float* depth, uint8_t* silhouette, OrthoFit* fit, OrthoSpanFn span) {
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
  // x R_row0 per column, one array per axis (so the origin loops vectorise).
  alignas(32) float ux[3][kRaycastMaxCrop];
  int u_lo = size, u_hi = -1;
  for (int u = 0; u < size; ++u) {
    const float x = crop_coord(f, 0, u, size);
    ux[0][u] = x * R[0]; ux[1][u] = x * R[1]; ux[2][u] = x * R[2];
    if (x >= bx0 && x <= bx1) {
      if (u < u_lo) u_lo = u;
      u_hi = u;
    }
  }
  std::memset(silhouette, 0, static_cast<size_t>(size) * size);
  if (depth)
    for (int i = 0; i < size * size; ++i) depth[i] = 0.0f;
  alignas(32) float o0[kRaycastMaxCrop], o1[kRaycastMaxCrop], o2[kRaycastMaxCrop];
  for (int v = 0; v < size; ++v) {
    const float y = crop_coord(f, 1, v, size);
    if (!(y >= by0 && y <= by1)) continue;
    const float vy[3] = {y * R[3], y * R[4], y * R[5]};
    uint8_t* srow = silhouette + static_cast<size_t>(v) * size;
    float* drow = depth ? depth + static_cast<size_t>(v) * size : nullptr;
    for (int u = u_lo; u <= u_hi; ++u) {
      o0[u] = (ux[0][u] + vy[0] + 0.5f) * gf;
      o1[u] = (ux[1][u] + vy[1] + 0.5f) * gf;
      o2[u] = (ux[2][u] + vy[2] + 0.5f) * gf;
    }
    if (u_lo <= u_hi)
      span(T, D, o0 + u_lo, o1 + u_lo, o2 + u_lo, u_hi - u_lo + 1, srow + u_lo,
           drow ? drow + u_lo : nullptr);
  }
  return Status::kOk;
}

}  // namespace

Status raycast_ortho_fitted(const VoxelGrid& grid, const float R[9], int size,
                            float margin, float* depth, uint8_t* silhouette,
                            OrthoFit* fit) {
  return ortho_fitted(grid, R, size, margin, depth, silhouette, fit, raycast_ortho_span);
}

Status raycast_ortho_fitted_scalar(const VoxelGrid& grid, const float R[9], int size,
                                   float margin, float* depth, uint8_t* silhouette,
                                   OrthoFit* fit) {
  return ortho_fitted(grid, R, size, margin, depth, silhouette, fit, ortho_span_scalar);
}

namespace {

// Per-render constants of a pinhole render: the walker's, the camera centre
// in voxel coordinates, the pixel range that can hit, and each column's a.
struct PinholeSetup {
  Tracer T;
  const float* R;
  float o[3];
  float is, gf, b_cy, b_fy;
  int u0, u1, v0, v1;
  float col_a[kRaycastMaxDim];
};

// False for an empty grid (nothing to trace).
bool pinhole_setup(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                   const Intrinsics& K, int width, int height, PinholeSetup* S) {
  Tracer& T = S->T;
  if (!occupied_box(grid, &T.box)) return false;
  tracer_init(grid, &T);
  S->R = R;
  const float gf = static_cast<float>(grid.g);
  const float is = 1.0f / scale;
  S->gf = gf;
  S->is = is;
  S->b_cy = K.cy;
  S->b_fy = K.fy;
  // p_obj(l) = R^T (l (a, b, 1) - t) / scale; the parameter l is z_cam.
  for (int a = 0; a < 3; ++a) {
    const float rt = R[a] * t[0] + R[3 + a] * t[1] + R[6 + a] * t[2];
    S->o[a] = (-rt * is + 0.5f) * gf;
  }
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
  S->u0 = u0; S->u1 = u1; S->v0 = v0; S->v1 = v1;
  for (int u = u0; u <= u1; ++u) S->col_a[u] = (static_cast<float>(u) + 0.5f - K.cx) / K.fx;
  return true;
}

inline float pinhole_row_b(const PinholeSetup& S, int v) {
  return (static_cast<float>(v) + 0.5f - S.b_cy) / S.b_fy;
}

// The ray of pixel (u, v), b = pinhole_row_b(v): hit and its z_cam.
inline bool pinhole_ray(const PinholeSetup& S, int u, float b, float* th) {
  const float* R = S.R;
  const float a = S.col_a[u];
  float d[3];
  for (int k = 0; k < 3; ++k)
    d[k] = (R[k] * a + R[3 + k] * b + R[6 + k]) * S.is * S.gf;
  RayDir D;
  make_dir(d, &D);
  return trace(S.T, S.o, D, 0.0f, th);
}

}  // namespace

Status raycast_pinhole(const VoxelGrid& grid, const float R[9],
                       const float t[3], float scale, const Intrinsics& K,
                       int width, int height, float* depth,
                       uint8_t* silhouette) {
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, silhouette);
  if (args != Status::kOk) return args;
  const size_t n = static_cast<size_t>(width) * height;
  std::memset(silhouette, 0, n);
  if (depth)
    for (size_t i = 0; i < n; ++i) depth[i] = 0.0f;
  PinholeSetup S;
  // An empty grid renders as an empty image, not an error.
  if (!pinhole_setup(grid, R, t, scale, K, width, height, &S)) return Status::kOk;
  for (int v = S.v0; v <= S.v1; ++v) {
    const float b = pinhole_row_b(S, v);
    uint8_t* srow = silhouette + static_cast<size_t>(v) * width;
    float* drow = depth ? depth + static_cast<size_t>(v) * width : nullptr;
    for (int u = S.u0; u <= S.u1; ++u) {
      float th = 0.0f;
      if (pinhole_ray(S, u, b, &th)) {
        srow[u] = 1;
        if (drow) drow[u] = th;
      }
    }
  }
  return Status::kOk;
}

namespace raycast_detail {

// The bounding box of raycast_pinhole's silhouette, tracing only what
// decides it: rows from the top and from the bottom until one hits, then in
// every row between only the columns left of and right of the box so far.
Status pinhole_silhouette_box(const VoxelGrid& grid, const float R[9], const float t[3],
                              float scale, const Intrinsics& K, int width, int height,
                              int box[4]) {
  static uint8_t dummy;
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, &dummy);
  if (args != Status::kOk) return args;
  int x0 = width, x1 = -1, y0 = height, y1 = -1;
  box[0] = x0; box[1] = y0; box[2] = x1; box[3] = y1;
  PinholeSetup S;
  if (!pinhole_setup(grid, R, t, scale, K, width, height, &S)) return Status::kOk;
  float th;
  // Leftmost hit of the row of b in [a, e], or e + 1.
  auto first_hit = [&](float b, int a, int e) {
    for (int u = a; u <= e; ++u)
      if (pinhole_ray(S, u, b, &th)) return u;
    return e + 1;
  };
  auto last_hit = [&](float b, int a, int e) {  // rightmost, or a - 1
    for (int u = e; u >= a; --u)
      if (pinhole_ray(S, u, b, &th)) return u;
    return a - 1;
  };
  // A row that holds a hit: its leftmost and rightmost widen the box.
  auto whole_row = [&](int v) {
    const float b = pinhole_row_b(S, v);
    const int l = first_hit(b, S.u0, S.u1);
    if (l > S.u1) return false;
    const int r = last_hit(b, l, S.u1);
    x0 = l < x0 ? l : x0;
    x1 = r > x1 ? r : x1;
    return true;
  };
  for (int v = S.v0; v <= S.v1 && y0 == height; ++v)
    if (whole_row(v)) y0 = v;
  if (y0 == height) return Status::kOk;  // no hit
  y1 = y0;
  for (int v = S.v1; v > y0; --v)
    if (whole_row(v)) {
      y1 = v;
      break;
    }
  for (int v = y0 + 1; v < y1; ++v) {
    const float b = pinhole_row_b(S, v);
    const int l = first_hit(b, S.u0, x0 - 1);
    if (l < x0) x0 = l;
    const int r = last_hit(b, x1 + 1, S.u1);
    if (r > x1) x1 = r;
  }
  box[0] = x0; box[1] = y0; box[2] = x1; box[3] = y1;
  return Status::kOk;
}

}  // namespace raycast_detail

}  // namespace hbeo::kernels
