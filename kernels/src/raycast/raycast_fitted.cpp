// raycast_pinhole_fitted: the perspective counterpart of raycast_ortho_fitted
// (raycast.h (c)), and its scalar form (_scalar: the scalar walker and the
// scalar projected box), its reference. Scalar float ops in a fixed order,
// no FMA.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hbeo/kernels/raycast.h"
#include "raycast_internal.h"

namespace hbeo::kernels {

namespace raycast_detail {

void projected_box_scalar(const VoxelGrid& grid, const Box& box, const CornerTables& Q,
                          ProjectedBox* out) {
  const int g = grid.g;
  float umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf, zmin = kInf;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      const uint64_t r = grid.rows[z * g + y];
      if (!r) continue;
      const int x0 = __builtin_ctzll(r), x1 = 64 - __builtin_clzll(r);
      for (int c = 0; c < 8; ++c) {
        const int i = (c & 1) ? x1 : x0, j = y + ((c >> 1) & 1), k = z + (c >> 2);
        float p[3];
        for (int a = 0; a < 3; ++a) p[a] = Q.qx[a][i] + (Q.qy[a][j] + Q.qz[a][k]);
        const float iz = 1.0f / p[2];
        const float u = p[0] * iz, v = p[1] * iz;
        umin = minf(umin, u);
        umax = maxf(umax, u);
        vmin = minf(vmin, v);
        vmax = maxf(vmax, v);
        zmin = minf(zmin, p[2]);
      }
    }
  out->umin = umin + 0.0f;
  out->umax = umax + 0.0f;
  out->vmin = vmin + 0.0f;
  out->vmax = vmax + 0.0f;
  out->zmin = zmin + 0.0f;
}

}  // namespace raycast_detail

namespace {

using namespace raycast_detail;

bool positive_finite(float x) { return x > 0.0f && x < __builtin_inff(); }

// The crop values every entry point checks first: all positive and finite.
bool crop_valid(const PinholeCrop& crop) {
  return positive_finite(crop.d_min) && positive_finite(crop.d_mean) &&
         positive_finite(crop.metric_width);
}

// Corner coordinate i of the grid along one axis, object units: i / g - 0.5
// (voxel i spans corners i and i + 1).
inline float corner_coord(int i, float gf) { return static_cast<float>(i) / gf - 0.5f; }

// The camera of the fitted perspective render. The orthographic fit gives
// the scale, k = metric_width / fit.side metres per object unit; the object
// goes to t = (-fit.center, d_min / k - z_near), so its nearest point sits at
// the input's nearest depth and its box centre on the optical axis; then K
// maps the bounding box of its projection onto the image with the adapter's
// rule (square side max(w, h) * (1 + 2 margin), centred). False when the
// values leave no usable camera (a corner within 1e-3 object units of the
// camera plane, an empty or non-finite box).
bool fitted_camera(const VoxelGrid& grid, const float R[9], const Box& box, float z_near,
                   int size, float margin, const PinholeCrop& crop, const OrthoFit& fit,
                   ProjectedBoxFn project, float t[3], Intrinsics* K, float hull[4]) {
  if (!positive_finite(fit.side)) return false;
  const float units_per_m = fit.side / crop.metric_width;
  t[0] = -fit.center[0];
  t[1] = -fit.center[1];
  t[2] = crop.d_min * units_per_m - z_near;
  if (!finitef(t[2])) return false;
  CornerTables Q;
  const float gf = static_cast<float>(grid.g);
  for (int i = 0; i <= grid.g; ++i) {
    const float c = corner_coord(i, gf);
    for (int a = 0; a < 3; ++a) {
      Q.qx[a][i] = R[3 * a] * c;
      Q.qy[a][i] = R[3 * a + 1] * c;
      Q.qz[a][i] = R[3 * a + 2] * c + t[a];
    }
  }
  ProjectedBox pb;
  project(grid, box, Q, &pb);
  if (!(pb.zmin > 1e-3f)) return false;
  const float side = maxf(pb.umax - pb.umin, pb.vmax - pb.vmin) * (1.0f + 2.0f * margin);
  if (!positive_finite(side)) return false;
  const float f = static_cast<float>(size) / side;
  const float c = 0.5f * static_cast<float>(size);
  *K = Intrinsics{f, f, c - 0.5f * (pb.umin + pb.umax) * f, c - 0.5f * (pb.vmin + pb.vmax) * f};
  hull[0] = f * pb.umin + K->cx;
  hull[1] = f * pb.umax + K->cx;
  hull[2] = f * pb.vmin + K->cy;
  hull[3] = f * pb.vmax + K->cy;
  return finitef(f) && finitef(K->cx) && finitef(K->cy);
}

// raycast_pinhole_fitted and its scalar form, one code: the orthographic
// fit without its image, the camera from the projection's box, one pinhole
// render; where no camera is usable or the render refuses it (before it
// writes), the orthographic image is left in the buffers. reference: the
// scalar kernels throughout, else the dispatched ones.
Status pinhole_fitted(const VoxelGrid& grid, const float R[9], int size, float margin,
                      const PinholeCrop& crop, float* depth, uint8_t* silhouette, OrthoFit* fit,
                      bool reference) {
  if (depth == nullptr || silhouette == nullptr || fit == nullptr) return Status::kInvalidArgument;
  if (!crop_valid(crop)) return Status::kInvalidArgument;
  Box occ;
  float z_near;
  Status s = ortho_fit_near(grid, R, size, margin, fit, &occ, &z_near);
  if (s != Status::kOk) return s;
  float t[3], hull[4];
  Intrinsics K;
  const bool camera = fitted_camera(grid, R, occ, z_near, size, margin, crop, *fit,
                                    reference ? projected_box_scalar : raycast_projected_box, t,
                                    &K, hull);
  if (camera)
    s = pinhole_render_hull(grid, R, t, 1.0f, K, size, size, depth, silhouette, occ, hull,
                            reference);
  if (!camera || s != Status::kOk) {
    (reference ? raycast_ortho_fitted_scalar : raycast_ortho_fitted)(grid, R, size, margin, depth,
                                                                     silhouette, fit);
    return camera ? s : Status::kEmptyMask;
  }
  const size_t px = static_cast<size_t>(size) * static_cast<size_t>(size);
  for (size_t p = 0; p < px; ++p)
    if (silhouette[p] != 0) return Status::kOk;
  return Status::kEmptyMask;
}

}  // namespace

Status raycast_pinhole_fitted(const VoxelGrid& grid, const float R[9], int size,
                              float margin, const PinholeCrop& crop, float* depth,
                              uint8_t* silhouette, OrthoFit* fit) {
  return pinhole_fitted(grid, R, size, margin, crop, depth, silhouette, fit, false);
}

Status raycast_pinhole_fitted_scalar(const VoxelGrid& grid, const float R[9], int size,
                                     float margin, const PinholeCrop& crop, float* depth,
                                     uint8_t* silhouette, OrthoFit* fit) {
  return pinhole_fitted(grid, R, size, margin, crop, depth, silhouette, fit, true);
}

Status raycast_pinhole_fitted_camera(const VoxelGrid& grid, const float R[9], int size,
                                     float margin, const PinholeCrop& crop, float t[3],
                                     Intrinsics* K, OrthoFit* fit) {
  if (t == nullptr || K == nullptr || fit == nullptr) return Status::kInvalidArgument;
  if (!crop_valid(crop)) return Status::kInvalidArgument;
  Box occ;
  float z_near;
  const Status s = ortho_fit_near(grid, R, size, margin, fit, &occ, &z_near);
  if (s != Status::kOk) return s;
  float hull[4];
  return fitted_camera(grid, R, occ, z_near, size, margin, crop, *fit, raycast_projected_box, t, K,
                       hull)
             ? Status::kOk
             : Status::kEmptyMask;
}

}  // namespace hbeo::kernels
