// Brute-force references for the raycaster: the fitted box from every
// occupied voxel, and per pixel a ray/box slab test against every occupied
// voxel whose projection can cover it. Slow and plain, for tests only.
#include <cstring>

#include "hbeo/kernels/raycast.h"
#include "raycast_common.h"

namespace hbeo::kernels {
namespace {

using namespace raycast_detail;

constexpr float kInf = 3.0e38f;

inline int floor_i(float x) {
  if (!(x > -1.0e9f)) return -1000000000;
  if (x > 1.0e9f) return 1000000000;
  int i = static_cast<int>(x);
  return (static_cast<float>(i) > x) ? i - 1 : i;
}

inline bool occ(const VoxelGrid& grid, int x, int y, int z) {
  return (grid.rows[z * grid.g + y] >> x) & 1u;
}

// Line o + t d against the box [lo, hi] (object units), t >= tmin_allowed.
bool slab(const float o[3], const float d[3], const float lo[3],
          const float hi[3], float tmin_allowed, float* t_enter) {
  float t0 = tmin_allowed, t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0f) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    float ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) { const float s = ta; ta = tb; tb = s; }
    t0 = maxf(t0, ta);
    t1 = minf(t1, tb);
  }
  if (!(t0 <= t1)) return false;
  *t_enter = t0;
  return true;
}

void voxel_box(int x, int y, int z, int g, float lo[3], float hi[3]) {
  const float hh = 0.5f / static_cast<float>(g);
  const int idx[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) {
    const float c = voxel_centre(idx[a], g);
    lo[a] = c - hh;
    hi[a] = c + hh;
  }
}

// Records a hit with entry t at pixel i (nearest wins).
inline void splat(int i, float t, float* best, uint8_t* sil) {
  if (!sil[i] || t < best[i]) best[i] = t;
  sil[i] = 1;
}

}  // namespace

Status raycast_ortho_fitted_ref(const VoxelGrid& grid, const float R[9],
                                int size, float margin, float* depth,
                                uint8_t* silhouette, OrthoFit* fit) {
  if (!R || !silhouette || !grid_valid(grid)) return Status::kInvalidArgument;
  if (size <= 0 || !finitef(margin) || margin < 0.0f || margin > 16.0f ||
      !rotation_finite(R))
    return Status::kInvalidArgument;
  if (size > kRaycastMaxCrop) return Status::kSizeTooLarge;
  const int g = grid.g;
  const float h = 1.0f / static_cast<float>(g);
  const float ex = cube_half_extent(R, h), ey = cube_half_extent(R + 3, h);
  float xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
  int n = 0;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        if (!occ(grid, x, y, z)) continue;
        ++n;
        const float cx = voxel_centre(x, g), cy = voxel_centre(y, g),
                    cz = voxel_centre(z, g);
        const float px = project_row(R, cx, cy, cz);
        const float py = project_row(R + 3, cx, cy, cz);
        xmin = minf(xmin, px - ex);
        xmax = maxf(xmax, px + ex);
        ymin = minf(ymin, py - ey);
        ymax = maxf(ymax, py + ey);
      }
  if (n == 0) return Status::kEmptyMask;
  OrthoFit f;
  fit_from_box(xmin, xmax, ymin, ymax, margin, &f);
  if (fit) *fit = f;

  const int np = size * size;
  static float best[kRaycastMaxCrop * kRaycastMaxCrop];  // test-only reference
  std::memset(silhouette, 0, static_cast<size_t>(np));
  const float dir[3] = {R[6], R[7], R[8]};
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        if (!occ(grid, x, y, z)) continue;
        const float cx = voxel_centre(x, g), cy = voxel_centre(y, g),
                    cz = voxel_centre(z, g);
        const float px = project_row(R, cx, cy, cz);
        const float py = project_row(R + 3, cx, cy, cz);
        // Pixel range that can see the projected cube, one pixel of slack.
        const float sf = static_cast<float>(size);
        int u0 = floor_i(((px - ex - f.center[0]) / f.side + 0.5f) * sf - 0.5f) - 1;
        int u1 = floor_i(((px + ex - f.center[0]) / f.side + 0.5f) * sf - 0.5f) + 2;
        int v0 = floor_i(((py - ey - f.center[1]) / f.side + 0.5f) * sf - 0.5f) - 1;
        int v1 = floor_i(((py + ey - f.center[1]) / f.side + 0.5f) * sf - 0.5f) + 2;
        if (u0 < 0) u0 = 0;
        if (v0 < 0) v0 = 0;
        if (u1 > size - 1) u1 = size - 1;
        if (v1 > size - 1) v1 = size - 1;
        float lo[3], hi[3];
        voxel_box(x, y, z, g, lo, hi);
        for (int v = v0; v <= v1; ++v) {
          const float cyc = crop_coord(f, 1, v, size);
          for (int u = u0; u <= u1; ++u) {
            const float cxc = crop_coord(f, 0, u, size);
            const float o[3] = {cxc * R[0] + cyc * R[3], cxc * R[1] + cyc * R[4],
                                cxc * R[2] + cyc * R[5]};
            float t;
            if (slab(o, dir, lo, hi, -kInf, &t)) splat(v * size + u, t, best, silhouette);
          }
        }
      }
  if (depth)
    for (int i = 0; i < np; ++i) depth[i] = silhouette[i] ? best[i] : 0.0f;
  return Status::kOk;
}

Status raycast_pinhole_ref(const VoxelGrid& grid, const float R[9],
                           const float t[3], float scale, const Intrinsics& K,
                           int width, int height, float* depth,
                           uint8_t* silhouette) {
  const Status args = check_pinhole_args(grid, R, t, scale, K, width, height, silhouette);
  if (args != Status::kOk) return args;
  const int g = grid.g;
  const size_t np = static_cast<size_t>(width) * height;
  static float best[kRaycastMaxDim * kRaycastMaxDim];  // test-only reference
  std::memset(silhouette, 0, np);
  const float is = 1.0f / scale;
  float o[3];
  for (int a = 0; a < 3; ++a)
    o[a] = -(R[a] * t[0] + R[3 + a] * t[1] + R[6 + a] * t[2]) * is;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        if (!occ(grid, x, y, z)) continue;
        float lo[3], hi[3];
        voxel_box(x, y, z, g, lo, hi);
        // Pixel range of the projected corners; whole image when a corner
        // is not in front of the camera.
        int u0 = 0, u1 = width - 1, v0 = 0, v1 = height - 1;
        bool front = true;
        float umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
        for (int c = 0; c < 8; ++c) {
          const float p[3] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1],
                              (c & 4) ? hi[2] : lo[2]};
          float q[3];
          for (int r = 0; r < 3; ++r)
            q[r] = (R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2]) * scale + t[r];
          if (!(q[2] > 1e-6f)) { front = false; break; }
          const float pu = K.fx * q[0] / q[2] + K.cx, pv = K.fy * q[1] / q[2] + K.cy;
          umin = minf(umin, pu); umax = maxf(umax, pu);
          vmin = minf(vmin, pv); vmax = maxf(vmax, pv);
        }
        if (front) {
          if (umax < -1.0f || vmax < -1.0f || umin > width + 1.0f || vmin > height + 1.0f)
            continue;
          const int a0 = floor_i(maxf(umin, -2.0f)) - 1, a1 = floor_i(minf(umax, width + 2.0f)) + 1;
          const int b0 = floor_i(maxf(vmin, -2.0f)) - 1, b1 = floor_i(minf(vmax, height + 2.0f)) + 1;
          u0 = a0 < 0 ? 0 : a0; u1 = a1 > width - 1 ? width - 1 : a1;
          v0 = b0 < 0 ? 0 : b0; v1 = b1 > height - 1 ? height - 1 : b1;
        }
        for (int v = v0; v <= v1; ++v) {
          const float b = (static_cast<float>(v) + 0.5f - K.cy) / K.fy;
          for (int u = u0; u <= u1; ++u) {
            const float a = (static_cast<float>(u) + 0.5f - K.cx) / K.fx;
            float d[3];
            for (int k = 0; k < 3; ++k) d[k] = (R[k] * a + R[3 + k] * b + R[6 + k]) * is;
            float te;
            if (slab(o, d, lo, hi, 0.0f, &te))
              splat(v * width + u, te, best, silhouette);
          }
        }
      }
  if (depth)
    for (size_t i = 0; i < np; ++i) depth[i] = silhouette[i] ? best[i] : 0.0f;
  return Status::kOk;
}

}  // namespace hbeo::kernels
