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

Status voxel_grid_build_bits(const uint8_t* bits, int g, VoxelGrid* out) {
  if (!bits || !out) return Status::kInvalidArgument;
  if (g < kBrick || g % kBrick != 0) return Status::kInvalidArgument;
  if (g > kMaxGrid) return Status::kSizeTooLarge;
  fill_grid(g, [bits](size_t i) { return ((bits[i >> 3] >> (i & 7u)) & 1u) != 0; }, out);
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

// The set-up of a fitted orthographic render (box, fit, the rays' direction
// and the per-column parts of their origins): one code for every variant, so
// only the walk differs; the fitted perspective render takes its fit.
struct OrthoSetup {
  Tracer T;
  OrthoFit f;
  RayDir D;
  float R[9];
  float gf, by0, by1;
  int size, u_lo, u_hi;
  // x R_row0 per column, one array per axis (so the origin loops vectorise).
  alignas(32) float ux[3][kRaycastMaxCrop];
};

// kNear: also *z_near, the least camera z of the occupied voxels (along R's
// third row; their nearest corner: the least centre z less a voxel's half
// extent), for the fitted perspective render.
template <bool kNear>
Status ortho_setup(const VoxelGrid& grid, const float R[9], int size, float margin,
                   OrthoSetup* S, float* z_near = nullptr) {
  if (!R || !grid_valid(grid)) return Status::kInvalidArgument;
  if (size <= 0 || !finitef(margin) || margin < 0.0f || margin > kMaxMargin ||
      !rotation_finite(R))
    return Status::kInvalidArgument;
  if (size > kRaycastMaxCrop) return Status::kSizeTooLarge;
  Tracer& T = S->T;
  if (!occupied_box(grid, &T.box)) return Status::kEmptyMask;
  tracer_init(grid, &T);
  const int g = grid.g;
  const float h = 1.0f / static_cast<float>(g);
  for (int i = 0; i < 9; ++i) S->R[i] = R[i];
  S->size = size;

  // Projected box: a row's projection is monotone in x, so its extremes sit
  // at the row's first and last occupied voxel. project_row's three products
  // per axis come from tables (the same products, so the same sums).
  constexpr int kRows = kNear ? 9 : 6;
  float pr[kRows][kMaxGrid];  // pr[k][i] = R[k] * voxel_centre(i, g)
  for (int i = 0; i < g; ++i) {
    const float c = voxel_centre(i, g);
    for (int k = 0; k < kRows; ++k) pr[k][i] = R[k] * c;
  }
  float xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf, zmin = kInf;
  for (int z = T.box.lo[2]; z <= T.box.hi[2]; ++z) {
    for (int y = T.box.lo[1]; y <= T.box.hi[1]; ++y) {
      const uint64_t r = grid.rows[z * g + y];
      if (!r) continue;
      const int x0 = __builtin_ctzll(r), x1 = 63 - __builtin_clzll(r);
      // project_row(R, c(x), c(y), c(z)) and project_row(R + 3, ...).
      const float px0 = pr[0][x0] + pr[1][y] + pr[2][z], px1 = pr[0][x1] + pr[1][y] + pr[2][z];
      const float py0 = pr[3][x0] + pr[4][y] + pr[5][z], py1 = pr[3][x1] + pr[4][y] + pr[5][z];
      xmin = minf(xmin, minf(px0, px1));
      xmax = maxf(xmax, maxf(px0, px1));
      ymin = minf(ymin, minf(py0, py1));
      ymax = maxf(ymax, maxf(py0, py1));
      if (kNear) {
        const float pz0 = pr[6][x0] + pr[7][y] + pr[8][z], pz1 = pr[6][x1] + pr[7][y] + pr[8][z];
        zmin = minf(zmin, minf(pz0, pz1));
      }
    }
  }
  if (kNear) *z_near = zmin - cube_half_extent(R + 6, h);
  const float ex = cube_half_extent(R, h), ey = cube_half_extent(R + 3, h);
  OrthoFit& f = S->f;
  fit_from_box(xmin - ex, xmax + ex, ymin - ey, ymax + ey, margin, &f);

  // Ray of pixel (u, v): o_obj = x R_row0 + y R_row1 (R^T of a camera point
  // on z = 0), direction R_row2; voxel coords p_v = (p_obj + 0.5) g.
  const float gf = static_cast<float>(g);
  S->gf = gf;
  const float dv[3] = {R[6] * gf, R[7] * gf, R[8] * gf};
  make_dir(dv, &S->D);
  // Pixels outside the projected box (the margin) cannot hit: not traced.
  const float bx0 = xmin - ex, bx1 = xmax + ex;
  S->by0 = ymin - ey;
  S->by1 = ymax + ey;
  int u_lo = size, u_hi = -1;
  for (int u = 0; u < size; ++u) {
    const float x = crop_coord(f, 0, u, size);
    S->ux[0][u] = x * R[0]; S->ux[1][u] = x * R[1]; S->ux[2][u] = x * R[2];
    if (x >= bx0 && x <= bx1) {
      if (u < u_lo) u_lo = u;
      u_hi = u;
    }
  }
  S->u_lo = u_lo;
  S->u_hi = u_hi;
  return Status::kOk;
}

// The origins of row v's traced rays (u_lo..u_hi); false when the row lies
// outside the projected box (nothing traced).
inline bool ortho_row(const OrthoSetup& S, int v, float* o0, float* o1, float* o2) {
  const float y = crop_coord(S.f, 1, v, S.size);
  if (!(y >= S.by0 && y <= S.by1)) return false;
  const float* R = S.R;
  const float vy[3] = {y * R[3], y * R[4], y * R[5]};
  const float gf = S.gf;
  for (int u = S.u_lo; u <= S.u_hi; ++u) {
    o0[u] = (S.ux[0][u] + vy[0] + 0.5f) * gf;
    o1[u] = (S.ux[1][u] + vy[1] + 0.5f) * gf;
    o2[u] = (S.ux[2][u] + vy[2] + 0.5f) * gf;
  }
  return true;
}

// raycast_ortho_fitted with the span kernel given.
Status ortho_fitted(const VoxelGrid& grid, const float R[9], int size, float margin,
                    float* depth, uint8_t* silhouette, OrthoFit* fit, OrthoSpanFn span) {
  if (!silhouette) return Status::kInvalidArgument;
  OrthoSetup S;
  const Status s = ortho_setup<false>(grid, R, size, margin, &S);
  if (s != Status::kOk) return s;
  if (fit) *fit = S.f;
  std::memset(silhouette, 0, static_cast<size_t>(size) * size);
  if (depth)
    for (int i = 0; i < size * size; ++i) depth[i] = 0.0f;
  const int u_lo = S.u_lo, u_hi = S.u_hi;
  if (u_lo > u_hi) return Status::kOk;
  alignas(32) float o0[kRaycastMaxCrop], o1[kRaycastMaxCrop], o2[kRaycastMaxCrop];
  for (int v = 0; v < size; ++v) {
    if (!ortho_row(S, v, o0, o1, o2)) continue;
    uint8_t* srow = silhouette + static_cast<size_t>(v) * size;
    float* drow = depth ? depth + static_cast<size_t>(v) * size : nullptr;
    span(S.T, S.D, o0 + u_lo, o1 + u_lo, o2 + u_lo, u_hi - u_lo + 1, srow + u_lo,
         drow ? drow + u_lo : nullptr);
  }
  return Status::kOk;
}

}  // namespace

namespace raycast_detail {

Status ortho_fit_near(const VoxelGrid& grid, const float R[9], int size, float margin,
                      OrthoFit* fit, Box* box, float* z_near) {
  OrthoSetup S;
  const Status s = ortho_setup<true>(grid, R, size, margin, &S, z_near);
  if (s != Status::kOk) return s;
  *fit = S.f;
  *box = S.T.box;
  return Status::kOk;
}

}  // namespace raycast_detail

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

namespace raycast_detail {

void pinhole_span_scalar(const Tracer& T, const PinholeRays& P, const float* a, float b, int n,
                         uint8_t* sil, float* depth) {
  for (int i = 0; i < n; ++i) {
    float d[3];
    pinhole_dir(P, a[i], b, d);
    RayDir D;
    make_dir(d, &D);
    float t = 0.0f;
    const bool hit = trace(T, P.o, D, 0.0f, &t);
    sil[i] = hit ? 1 : 0;
    if (depth) depth[i] = hit ? t : 0.0f;
  }
}

}  // namespace raycast_detail

namespace {

// Per-render constants of a pinhole render: the walker's, the rays (camera
// centre in voxel coordinates), the pixel range that can hit, and each
// column's a.
struct PinholeSetup {
  Tracer T;
  PinholeRays P;
  float b_cy, b_fy;
  int u0, u1, v0, v1;
  alignas(32) float col_a[kRaycastMaxDim];
};

// False for an empty grid (nothing to trace). occ: the grid's occupied box
// when the caller has it, else null; hull: the bounds {umin, umax, vmin,
// vmax} of the voxels' projection in pixels when the caller has them (every
// voxel in front of the camera), else null.
bool pinhole_setup(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                   const Intrinsics& K, int width, int height, const Box* occ,
                   const float* hull, PinholeSetup* S) {
  Tracer& T = S->T;
  if (occ)
    T.box = *occ;
  else if (!occupied_box(grid, &T.box))
    return false;
  tracer_init(grid, &T);
  PinholeRays& P = S->P;
  for (int i = 0; i < 9; ++i) P.R[i] = R[i];
  const float gf = static_cast<float>(grid.g);
  const float is = 1.0f / scale;
  P.gf = gf;
  P.is = is;
  S->b_cy = K.cy;
  S->b_fy = K.fy;
  // p_obj(l) = R^T (l (a, b, 1) - t) / scale; the parameter l is z_cam.
  for (int a = 0; a < 3; ++a) {
    const float rt = R[a] * t[0] + R[3 + a] * t[1] + R[6 + a] * t[2];
    P.o[a] = (-rt * is + 0.5f) * gf;
  }
  // Only pixels inside the projection of the voxels (the caller's hull) or
  // of the occupied box (one pixel of slack) can hit; when a box corner is
  // not in front of the camera, trace all.
  int u0 = 0, u1 = width - 1, v0 = 0, v1 = height - 1;
  {
    float umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
    bool front = true;
    if (hull) {
      umin = hull[0]; umax = hull[1];
      vmin = hull[2]; vmax = hull[3];
    }
    for (int c = 0; c < 8 && front && !hull; ++c) {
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

// raycast_pinhole with the span kernel given (and the occupied box and the
// projection's bounds, or null).
Status pinhole_render(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                      const Intrinsics& K, int width, int height, float* depth,
                      uint8_t* silhouette, const Box* occ, const float* hull,
                      PinholeSpanFn span) {
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, silhouette);
  if (args != Status::kOk) return args;
  // Zeros for every pixel; the span writes the traced ones itself.
  auto clear = [&](size_t from, size_t count) {
    std::memset(silhouette + from, 0, count);
    if (depth)
      for (size_t i = from; i < from + count; ++i) depth[i] = 0.0f;
  };
  const size_t n = static_cast<size_t>(width) * height;
  PinholeSetup S;
  // An empty grid renders as an empty image, not an error.
  if (!pinhole_setup(grid, R, t, scale, K, width, height, occ, hull, &S) || S.u0 > S.u1 ||
      S.v0 > S.v1) {
    clear(0, n);
    return Status::kOk;
  }
  const size_t w = static_cast<size_t>(width);
  clear(0, static_cast<size_t>(S.v0) * w);
  for (int v = S.v0; v <= S.v1; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    clear(row, static_cast<size_t>(S.u0));
    span(S.T, S.P, S.col_a + S.u0, pinhole_row_b(S, v), S.u1 - S.u0 + 1, silhouette + row + S.u0,
         depth ? depth + row + S.u0 : nullptr);
    clear(row + S.u1 + 1, w - 1 - static_cast<size_t>(S.u1));
  }
  clear(static_cast<size_t>(S.v1 + 1) * w, n - static_cast<size_t>(S.v1 + 1) * w);
  return Status::kOk;
}

}  // namespace

Status raycast_pinhole(const VoxelGrid& grid, const float R[9],
                       const float t[3], float scale, const Intrinsics& K,
                       int width, int height, float* depth,
                       uint8_t* silhouette) {
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, nullptr, nullptr,
                        raycast_pinhole_span);
}

Status raycast_pinhole_scalar(const VoxelGrid& grid, const float R[9], const float t[3],
                              float scale, const Intrinsics& K, int width, int height,
                              float* depth, uint8_t* silhouette) {
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, nullptr, nullptr,
                        pinhole_span_scalar);
}

namespace raycast_detail {

Status pinhole_render_hull(const VoxelGrid& grid, const float R[9], const float t[3],
                           float scale, const Intrinsics& K, int width, int height, float* depth,
                           uint8_t* silhouette, const Box& occ, const float hull[4],
                           bool reference) {
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, &occ, hull,
                        reference ? pinhole_span_scalar : raycast_pinhole_span);
}

}  // namespace raycast_detail

}  // namespace hbeo::kernels
