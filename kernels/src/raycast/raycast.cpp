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

float ortho_nearest_scalar(const Tracer& T, const RayDir& D, const float* o0,
                           const float* o1, const float* o2, int n, float bound) {
  for (int i = 0; i < n; ++i) {
    const float o[3] = {o0[i], o1[i], o2[i]};
    float t = 0.0f;
    if (trace(T, o, D, -kInf, &t) && t < bound) bound = t;
  }
  return bound;
}

}  // namespace raycast_detail

namespace {

// ---- Culling for the nearest hit ---------------------------------------
//
// The nearest-hit pass of the fitted perspective render (ortho_fitted_nearest)
// traces only the rays that can still lower its minimum: first those of the
// voxel reaching nearest (for a bound), then those inside the padded pixel
// rectangle of a row segment: the voxels of a (y, z) row from the first to
// the last occupied one whose grown lowest camera z is below the bound. A
// ray outside all of them has no hit below the bound, so the minimum is the
// same bits as tracing every ray.
//
// Why the padding is enough. The walker reports a hit on voxel V with
// parameter t for a pixel's float ray (origin and direction as the setup
// computes them) only when, at t, the computed position lies in V's row cell
// with its x cell in V's bit range, t being the cell's entry or an x face.
// Each such position is a few float operations (sub, mul, add; no FMA) on
// values of magnitude at most M = |ray origin| + g voxel units (inside the
// occupied box every position is within g of the grid, and t |d| there is
// at most M), so it is within C M 2^-24 of the exact point of the float ray
// at t, C a small constant (under 32: at most ~8 roundings, each of relative
// error 2^-24, on terms bounded by 2M). With M <= 2^12 (checked: cull_ok,
// else no culling) that is under 2^-7 voxel: the float ray meets V grown by
// kCullGrow = 1/16 voxel per side, at camera z within 2^-7 voxel of t, so
// it meets the row segment's box grown by kCullGrow, whose lowest camera z
// is below t (the growth lowers it by at least 1/16 voxel, R a rotation:
// checked). That box's projection lies in a rectangle of camera x, y (the
// segment's end voxels' centres +- a grown voxel's half-extents under R,
// computed in float: roundings of ~1e-7 of values under 2^18 pixels, under
// 1/4 pixel); the pixel's crop coordinate is 2 to 4 float roundings (under
// 1/4 pixel) from the exact one of pixel u + 0.5; the mask adds one whole
// pixel of slack on every side. Cells of the mask may be coarser than one
// pixel: coarser only adds pixels.
constexpr float kCullGrow = 1.0f / 16.0f;  // voxel units, each side
constexpr int kCullCells = 64;            // mask cells per row and per column

struct CullMask {
  int u0, u1, v0, v1;  // the region it covers (the render traces no pixel outside)
  int su, sv;          // a cell is 2^su columns by 2^sv rows
  bool all;            // no culling: every pixel of the region is traced
  uint64_t rows[kCullCells];
};

inline int cull_shift(int n) {  // smallest s with ceil(n / 2^s) <= kCullCells
  int s = 0;
  while (((n - 1) >> s) >= kCullCells) ++s;
  return s;
}

void cull_begin(CullMask* M, int u0, int u1, int v0, int v1) {
  M->u0 = u0; M->u1 = u1; M->v0 = v0; M->v1 = v1;
  M->su = u1 >= u0 ? cull_shift(u1 - u0 + 1) : 0;
  M->sv = v1 >= v0 ? cull_shift(v1 - v0 + 1) : 0;
  M->all = false;
  for (uint64_t& r : M->rows) r = 0;
}

struct PixelRect {
  int u0, u1, v0, v1;
};

// The pixels (u, v) of M's region with ulo <= u + 0.5 <= uhi and vlo <= v +
// 0.5 <= vhi (image coordinates, unpadded), plus one pixel on every side;
// false when none. NaN bounds (excluded by the checks) give the region.
bool cull_pixels(const CullMask& M, double ulo, double uhi, double vlo, double vhi,
                 PixelRect* r) {
  if (!(ulo <= uhi && vlo <= vhi)) {
    *r = PixelRect{M.u0, M.u1, M.v0, M.v1};
    return M.u0 <= M.u1 && M.v0 <= M.v1;
  }
  // u + 0.5 in [ulo - 1, uhi + 1]: u in [ceil(ulo - 1.5), floor(uhi + 0.5)].
  const double ua = __builtin_ceil(ulo - 1.5), ub = __builtin_floor(uhi + 0.5);
  const double va = __builtin_ceil(vlo - 1.5), vb = __builtin_floor(vhi + 0.5);
  if (ub < M.u0 || ua > M.u1 || vb < M.v0 || va > M.v1) return false;
  r->u0 = ua < M.u0 ? M.u0 : static_cast<int>(ua);
  r->u1 = ub > M.u1 ? M.u1 : static_cast<int>(ub);
  r->v0 = va < M.v0 ? M.v0 : static_cast<int>(va);
  r->v1 = vb > M.v1 ? M.v1 : static_cast<int>(vb);
  return true;
}

void cull_fill(CullMask* M, const PixelRect& r) {
  const uint64_t bits = bit_range((r.u0 - M->u0) >> M->su, (r.u1 - M->u0) >> M->su);
  for (int k = (r.v0 - M->v0) >> M->sv; k <= (r.v1 - M->v0) >> M->sv; ++k) M->rows[k] |= bits;
}

// Calls f(a, e) for each run [a, e] of pixels of row v (in the region) that
// the mask keeps, left to right.
template <class F>
inline void cull_runs(const CullMask& M, int v, F&& f) {
  if (M.all) {
    f(M.u0, M.u1);
    return;
  }
  uint64_t bits = M.rows[(v - M.v0) >> M.sv];
  while (bits) {
    const int c0 = __builtin_ctzll(bits);
    const uint64_t rest = ~(bits >> c0);
    const int c1 = rest ? c0 + __builtin_ctzll(rest) - 1 : 63;
    bits = c1 >= 63 ? 0 : bits & (~uint64_t{0} << (c1 + 1));
    const int a = M.u0 + (c0 << M.su);
    const int e = M.u0 + ((c1 + 1) << M.su) - 1;
    f(a, e < M.u1 ? e : M.u1);
  }
}

// The magnitudes the padding argument above needs: ray origins within 2^12
// voxel units, pixel coordinates within 2^18.
constexpr double kCullMaxVoxel = 4096.0, kCullMaxPixel = 262144.0;

// The set-up of a fitted orthographic render (box, fit, the rays' direction
// and the per-column parts of their origins): one code for every variant and
// for the render and its nearest-hit form, so only the walk differs.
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

// R close to a rotation (the rows' dot products within 1e-2 of an
// orthonormal matrix's), as the padding argument assumes.
bool rotation_like(const float R[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k) dot += static_cast<double>(R[3 * i + k]) * R[3 * j + k];
      const double want = i == j ? 1.0 : 0.0;
      if (!(dot - want < 1e-2 && want - dot < 1e-2)) return false;
    }
  return true;
}

Status ortho_setup(const VoxelGrid& grid, const float R[9], int size, float margin,
                   OrthoSetup* S) {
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
  float pr[6][kMaxGrid];  // pr[k][i] = R[k] * voxel_centre(i, g)
  for (int i = 0; i < g; ++i) {
    const float c = voxel_centre(i, g);
    for (int k = 0; k < 6; ++k) pr[k][i] = R[k] * c;
  }
  float xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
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
    }
  }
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

// The rows inside the projected box, v_lo..v_hi (ortho_row's test; the crop
// coordinate is monotone in v), and whether the magnitudes the culling
// argument needs hold: every origin within kCullMaxVoxel voxel units (the
// crop's camera coordinates are within |centre| + side), pixel coordinates
// within kCullMaxPixel, a positive crop.
bool ortho_cull_setup(const OrthoSetup& S, int g, int* v_lo, int* v_hi) {
  *v_lo = S.size;
  *v_hi = -1;
  for (int v = 0; v < S.size; ++v) {
    const float y = crop_coord(S.f, 1, v, S.size);
    if (y >= S.by0 && y <= S.by1) {
      if (v < *v_lo) *v_lo = v;
      *v_hi = v;
    }
  }
  const OrthoFit& f = S.f;
  const double cmax = static_cast<double>(absf(f.center[0])) + absf(f.center[1]) + f.side;
  return rotation_like(S.R) && f.side > 0.0f && (cmax * 2.0 + 1.0) * g <= kCullMaxVoxel &&
         (cmax / f.side + 1.0) * S.size <= kCullMaxPixel;
}

// Row v's part of the origins: y R_row1; false when the row lies outside
// the projected box (nothing traced).
inline bool ortho_row_y(const OrthoSetup& S, int v, float vy[3]) {
  const float y = crop_coord(S.f, 1, v, S.size);
  if (!(y >= S.by0 && y <= S.by1)) return false;
  vy[0] = y * S.R[3];
  vy[1] = y * S.R[4];
  vy[2] = y * S.R[5];
  return true;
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
  const Status s = ortho_setup(grid, R, size, margin, &S);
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

Status ortho_fitted_nearest(const VoxelGrid& grid, const float R[9], int size, float margin,
                            OrthoFit* fit, float* z_near, Box* box) {
  OrthoSetup S;
  const Status s = ortho_setup(grid, R, size, margin, &S);
  if (s != Status::kOk) return s;
  if (fit) *fit = S.f;
  if (box) *box = S.T.box;
  float best = __builtin_inff();
  const int u_lo = S.u_lo, u_hi = S.u_hi;
  int v_lo, v_hi;
  const bool cull_ok = ortho_cull_setup(S, grid.g, &v_lo, &v_hi);
  if (u_lo <= u_hi && v_lo <= v_hi) {
    // Origins 64 rays at a time (a small frame: the stack bound, check-stack).
    constexpr int kChunk = kRaycastMaxCrop / 4;
    alignas(32) float o0[kChunk], o1[kChunk], o2[kChunk];
    // best against the rays a..e of the row whose y R_row1 is vy.
    auto nearest_run = [&](const float vy[3], int a, int e) {
      for (int c = a; c <= e; c += kChunk) {
        const int n = e - c + 1 < kChunk ? e - c + 1 : kChunk;
        for (int i = 0; i < n; ++i) {  // ortho_row's origins
          o0[i] = (S.ux[0][c + i] + vy[0] + 0.5f) * S.gf;
          o1[i] = (S.ux[1][c + i] + vy[1] + 0.5f) * S.gf;
          o2[i] = (S.ux[2][c + i] + vy[2] + 0.5f) * S.gf;
        }
        best = raycast_ortho_nearest(S.T, S.D, o0, o1, o2, n, best);
      }
    };
    CullMask M;
    cull_begin(&M, u_lo, u_hi, v_lo, v_hi);
    M.all = true;
    // Camera x, y, z of voxel centres, linear in the voxel indices (float:
    // its roundings are far inside the growth), and a voxel's half-extents
    // grown by kCullGrow.
    const int g = grid.g;
    const double ig = 1.0 / g;
    float L[3][4], hv[3];
    for (int j = 0; j < 3; ++j) {
      const float* row = R + 3 * j;
      double c0 = 0.0;
      for (int a = 0; a < 3; ++a) {
        L[j][a] = static_cast<float>(row[a] * ig);
        c0 += row[a] * (0.5 * ig - 0.5);
      }
      L[j][3] = static_cast<float>(c0);
      hv[j] = static_cast<float>((absf(row[0]) + absf(row[1]) + absf(row[2])) * (0.5 + kCullGrow) * ig);
    }
    const double k = size / static_cast<double>(S.f.side);
    const double uoff = 0.5 * size - S.f.center[0] * k, voff = 0.5 * size - S.f.center[1] * k;
    // The padded pixel rectangle of the voxels x0..x1 of row (y, z).
    auto row_rect = [&](int x0, int x1, int y, int z, PixelRect* r) {
      const float bx = L[0][1] * y + L[0][2] * z + L[0][3], by = L[1][1] * y + L[1][2] * z + L[1][3];
      const float xa = L[0][0] * x0 + bx, xb = L[0][0] * x1 + bx;
      const float ya = L[1][0] * x0 + by, yb = L[1][0] * x1 + by;
      return cull_pixels(M, (minf(xa, xb) - hv[0]) * k + uoff, (maxf(xa, xb) + hv[0]) * k + uoff,
                         (minf(ya, yb) - hv[1]) * k + voff, (maxf(ya, yb) + hv[1]) * k + voff, r);
    };
    // The voxel reaching nearest.
    int fx = -1, fy = 0, fzi = 0;
    float fz = __builtin_inff();
    if (cull_ok)
      for (int z = S.T.box.lo[2]; z <= S.T.box.hi[2]; ++z)
        for (int y = S.T.box.lo[1]; y <= S.T.box.hi[1]; ++y) {
          const uint64_t r = grid.rows[z * g + y];
          if (!r) continue;
          const int x0 = __builtin_ctzll(r), x1 = 63 - __builtin_clzll(r);
          const float bz = L[2][1] * y + L[2][2] * z + L[2][3];
          const float z0 = L[2][0] * x0 + bz, z1 = L[2][0] * x1 + bz;
          if (z0 < fz) { fz = z0; fx = x0; fy = y; fzi = z; }
          if (z1 < fz) { fz = z1; fx = x1; fy = y; fzi = z; }
        }
    PixelRect fr;
    if (fx >= 0 && row_rect(fx, fx, fy, fzi, &fr)) {
      // The rays of the voxel reaching nearest first, for a bound close to
      // the minimum (hits of real rays, so exact); then only the rays of the
      // rows reaching below that bound: the others cannot lower it.
      for (int v = fr.v0; v <= fr.v1; ++v) {
        float vy[3];
        if (!ortho_row_y(S, v, vy)) continue;
        nearest_run(vy, fr.u0, fr.u1);
      }
      M.all = false;
      for (int z = S.T.box.lo[2]; z <= S.T.box.hi[2]; ++z)
        for (int y = S.T.box.lo[1]; y <= S.T.box.hi[1]; ++y) {
          uint64_t r = grid.rows[z * g + y];
          if (!r) continue;
          // The row's voxels whose grown lowest camera z, L20 x + bz - hz,
          // is below the bound: an interval of x (z is linear along the
          // row), taken one voxel wider for the float roundings.
          const float bz = L[2][1] * y + L[2][2] * z + L[2][3] - hv[2];
          const float lim = best - bz;  // those with L20 x < lim
          if (L[2][0] > 0.0f) {
            const float xm = lim / L[2][0] + 1.0f;  // x < xm
            if (!(xm > 0.0f)) continue;
            if (xm < 63.0f) r &= ~uint64_t{0} >> (63 - static_cast<int>(xm));
          } else if (L[2][0] < 0.0f) {
            const float xm = lim / L[2][0] - 1.0f;  // x > xm
            if (!(xm < 63.0f)) continue;
            if (xm > 0.0f) r &= ~uint64_t{0} << static_cast<int>(xm);
          } else if (!(0.0f < lim)) {
            continue;
          }
          if (!r) continue;
          const int x0 = __builtin_ctzll(r), x1 = 63 - __builtin_clzll(r);
          PixelRect px;
          if (row_rect(x0, x1, y, z, &px)) cull_fill(&M, px);
        }
    } else {
      // Every 4th ray of every 4th row first, for a bound close to the
      // minimum (hits of real rays, so exact): at most kChunk of them a row.
      float* q0 = o0;
      float* q1 = o1;
      float* q2 = o2;
      for (int v = 1; v < size; v += 4) {
        float vy[3];
        if (!ortho_row_y(S, v, vy)) continue;
        int n = 0;
        for (int u = u_lo + 1; u <= u_hi; u += 4, ++n) {
          q0[n] = (S.ux[0][u] + vy[0] + 0.5f) * S.gf;
          q1[n] = (S.ux[1][u] + vy[1] + 0.5f) * S.gf;
          q2[n] = (S.ux[2][u] + vy[2] + 0.5f) * S.gf;
        }
        if (n > 0) best = raycast_ortho_nearest(S.T, S.D, q0, q1, q2, n, best);
      }
    }
    // Every ray the mask keeps, each only while one of its hits could still
    // be below the bound.
    for (int v = v_lo; v <= v_hi; ++v) {
      float vy[3];
      if (!ortho_row_y(S, v, vy)) continue;
      cull_runs(M, v, [&](int a, int e) { nearest_run(vy, a, e); });
    }
  }
  *z_near = best;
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
// when the caller has it, else null.
bool pinhole_setup(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                   const Intrinsics& K, int width, int height, const Box* occ,
                   PinholeSetup* S) {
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

// raycast_pinhole with the span kernel given (and the occupied box, or null).
Status pinhole_render(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                      const Intrinsics& K, int width, int height, float* depth,
                      uint8_t* silhouette, const Box* occ, PinholeSpanFn span) {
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
  if (!pinhole_setup(grid, R, t, scale, K, width, height, occ, &S) || S.u0 > S.u1 ||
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
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, nullptr,
                        raycast_pinhole_span);
}

Status raycast_pinhole_scalar(const VoxelGrid& grid, const float R[9], const float t[3],
                              float scale, const Intrinsics& K, int width, int height,
                              float* depth, uint8_t* silhouette) {
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, nullptr,
                        pinhole_span_scalar);
}

namespace raycast_detail {

Status pinhole_render_box(const VoxelGrid& grid, const float R[9], const float t[3], float scale,
                          const Intrinsics& K, int width, int height, float* depth,
                          uint8_t* silhouette, const Box& occ) {
  return pinhole_render(grid, R, t, scale, K, width, height, depth, silhouette, &occ,
                        raycast_pinhole_span);
}

// The bounding box of raycast_pinhole's silhouette, tracing only what
// decides it: rows from the top and from the bottom until one hits, then in
// every row between only the columns left of and right of the box so far.
// Rays go through the dispatched span eight at a time; a packet may trace a
// few rays past the first hit, which changes nothing (each ray's answer is
// its own).
Status pinhole_silhouette_box(const VoxelGrid& grid, const float R[9], const float t[3],
                              float scale, const Intrinsics& K, int width, int height,
                              const Box* occ, int box[4]) {
  static uint8_t dummy;
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, &dummy);
  if (args != Status::kOk) return args;
  int x0 = width, x1 = -1, y0 = height, y1 = -1;
  box[0] = x0; box[1] = y0; box[2] = x1; box[3] = y1;
  PinholeSetup S;
  if (!pinhole_setup(grid, R, t, scale, K, width, height, occ, &S)) return Status::kOk;
  constexpr int kPacket = 8;
  uint8_t hit[kPacket];
  // Leftmost hit of the row of b in [a, e], or e + 1.
  auto first_hit = [&](float b, int a, int e) {
    for (int u = a; u <= e; u += kPacket) {
      const int n = e - u + 1 < kPacket ? e - u + 1 : kPacket;
      raycast_pinhole_span(S.T, S.P, S.col_a + u, b, n, hit, nullptr);
      for (int i = 0; i < n; ++i)
        if (hit[i]) return u + i;
    }
    return e + 1;
  };
  auto last_hit = [&](float b, int a, int e) {  // rightmost, or a - 1
    for (int u = e; u >= a; u -= kPacket) {
      const int n = u - a + 1 < kPacket ? u - a + 1 : kPacket;
      raycast_pinhole_span(S.T, S.P, S.col_a + (u - n + 1), b, n, hit, nullptr);
      for (int i = n - 1; i >= 0; --i)
        if (hit[i]) return u - n + 1 + i;
    }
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
  // The rows between, from the middle outwards: the widest rows usually come
  // first, so fewer columns are left to trace in the others (the box is the
  // same in any order: each row can only widen it to its own extreme hits).
  const int mid = (y0 + y1) / 2;
  for (int k = 0; k < 2 * (y1 - y0); ++k) {
    const int v = (k & 1) ? mid + 1 + k / 2 : mid - k / 2;
    if (v <= y0 || v >= y1) continue;
    const float b = pinhole_row_b(S, v);
    const int nl = x0 - S.u0, nr = S.u1 - x1;  // columns left and right of the box
    if (nl > 0 && nr > 0 && nl + nr <= kPacket) {  // both sides in one packet
      float a[kPacket];
      for (int i = 0; i < nl; ++i) a[i] = S.col_a[S.u0 + i];
      for (int i = 0; i < nr; ++i) a[nl + i] = S.col_a[x1 + 1 + i];
      raycast_pinhole_span(S.T, S.P, a, b, nl + nr, hit, nullptr);
      int l = x0, r = x1;
      for (int i = nl - 1; i >= 0; --i)
        if (hit[i]) l = S.u0 + i;
      for (int i = 0; i < nr; ++i)
        if (hit[nl + i]) r = x1 + 1 + i;
      x0 = l;
      x1 = r;
      continue;
    }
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
