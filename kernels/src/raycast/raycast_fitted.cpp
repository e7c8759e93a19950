// raycast_pinhole_fitted: the perspective counterpart of raycast_ortho_fitted
// (raycast.h (c)), and today's three-pass form of it (_scalar, every pass the
// scalar walker), its reference. Scalar float ops in a fixed order, no FMA.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hbeo/kernels/depth.h"
#include "hbeo/kernels/raycast.h"
#include "raycast_internal.h"

namespace hbeo::kernels {

namespace {

bool positive_finite(float x) { return x > 0.0f && x < __builtin_inff(); }

// The crop's virtual pinhole camera after the orthographic pass, whose
// nearest hit has camera z z_near (+inf: no hit): the object moved so its
// nearest visible point sits at the input's nearest depth and its box centre
// on the optical axis; focal length size * d_mean / width. False when the
// pass has no hit or no usable fit.
// (refit_to_box below maps pass 1's silhouette box onto the crop with the
// adapter's rule: square side max(w, h) * (1 + 2 margin), centred.)
bool place_crop_camera(float z_near, int size, const PinholeCrop& crop, const OrthoFit& fit,
                       float t[3], Intrinsics* K) {
  if (!(z_near < __builtin_inff()) || !positive_finite(fit.side)) return false;
  const float units_per_m = fit.side / crop.metric_width;
  t[0] = -fit.center[0];
  t[1] = -fit.center[1];
  t[2] = crop.d_min * units_per_m - z_near;
  const float f = static_cast<float>(size) * crop.d_mean / crop.metric_width;
  const float c = 0.5f * static_cast<float>(size);
  *K = Intrinsics{f, f, c, c};
  return true;
}

Intrinsics refit_to_box(const Intrinsics& K, int x0, int y0, int x1, int y1, int size,
                        float margin) {
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  const float side = static_cast<float>(w > h ? w : h) * (1.0f + 2.0f * margin);
  const float g = static_cast<float>(size) / side;
  const float c = 0.5f * static_cast<float>(size);
  const float cx = 0.5f * static_cast<float>(x0 + x1 + 1);
  const float cy = 0.5f * static_cast<float>(y0 + y1 + 1);
  return Intrinsics{K.fx * g, K.fy * g, (K.cx - cx) * g + c, (K.cy - cy) * g + c};
}

}  // namespace

// Same bits as raycast_pinhole_fitted_scalar, for less work: the ortho pass
// reduced to its fit and its nearest hit (all the passes after it use, and
// the dispatched walk stops each ray once it cannot beat the nearest so far),
// pass 1 reduced to the silhouette's bounding box (all it decides), and
// pass 2 through the dispatched span kernel; the occupied box found once.
// Where the scalar path returns with an earlier pass's image in the buffers,
// that image is rendered here too (rare: no hit, or crop values that make a
// camera the checks refuse).
Status raycast_pinhole_fitted(const VoxelGrid& grid, const float R[9], int size,
                              float margin, const PinholeCrop& crop, float* depth,
                              uint8_t* silhouette, OrthoFit* fit) {
  if (depth == nullptr || silhouette == nullptr || fit == nullptr) return Status::kInvalidArgument;
  if (!positive_finite(crop.d_min) || !positive_finite(crop.d_mean) ||
      !positive_finite(crop.metric_width))
    return Status::kInvalidArgument;
  float z_near;
  raycast_detail::Box occ;
  Status s = raycast_detail::ortho_fitted_nearest(grid, R, size, margin, fit, &z_near, &occ);
  if (s != Status::kOk) return s;
  const size_t px = static_cast<size_t>(size) * static_cast<size_t>(size);
  auto with_ortho_image = [&](Status st) {
    raycast_ortho_fitted(grid, R, size, margin, depth, silhouette, fit);
    return st;
  };
  float t[3];
  Intrinsics K;
  if (!place_crop_camera(z_near, size, crop, *fit, t, &K)) return with_ortho_image(Status::kEmptyMask);
  // Pass 1: where the silhouette lands; its box fixes the refit of pass 2.
  int box[4];
  s = raycast_detail::pinhole_silhouette_box(grid, R, t, 1.0f, K, size, size, &occ, box);
  if (s != Status::kOk) return with_ortho_image(s);
  const int x0 = box[0], y0 = box[1], x1 = box[2], y1 = box[3];
  if (x1 < 0) {  // the scalar path's buffers hold pass 1's empty render here
    std::memset(silhouette, 0, px);
    for (size_t p = 0; p < px; ++p) depth[p] = 0.0f;
    return Status::kEmptyMask;
  }
  const Intrinsics K2 = refit_to_box(K, x0, y0, x1, y1, size, margin);
  // Pass 2: the same view scaled and shifted onto the crop.
  s = raycast_detail::pinhole_render_box(grid, R, t, 1.0f, K2, size, size, depth, silhouette, occ);
  if (s != Status::kOk) {  // refused before it wrote: pass 1's image stays
    raycast_detail::pinhole_render_box(grid, R, t, 1.0f, K, size, size, depth, silhouette, occ);
    return s;
  }
  for (size_t p = 0; p < px; ++p)
    if (silhouette[p] != 0) return Status::kOk;
  return Status::kEmptyMask;
}

Status raycast_pinhole_fitted_scalar(const VoxelGrid& grid, const float R[9], int size,
                                     float margin, const PinholeCrop& crop, float* depth,
                                     uint8_t* silhouette, OrthoFit* fit) {
  if (depth == nullptr || silhouette == nullptr || fit == nullptr) return Status::kInvalidArgument;
  if (!positive_finite(crop.d_min) || !positive_finite(crop.d_mean) ||
      !positive_finite(crop.metric_width))
    return Status::kInvalidArgument;
  Status s = raycast_ortho_fitted_scalar(grid, R, size, margin, depth, silhouette, fit);
  if (s != Status::kOk) return s;
  const size_t px = static_cast<size_t>(size) * static_cast<size_t>(size);
  float t[3];
  Intrinsics K;
  if (!place_crop_camera(render_near_depth(silhouette, depth, size * size), size, crop, *fit, t,
                         &K))
    return Status::kEmptyMask;
  // Pass 1: where the silhouette lands; its box fixes the refit of pass 2.
  s = raycast_pinhole_scalar(grid, R, t, 1.0f, K, size, size, depth, silhouette);
  if (s != Status::kOk) return s;
  int x0 = size, y0 = size, x1 = -1, y1 = -1;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (silhouette[static_cast<size_t>(y) * size + x] != 0) {
        x0 = x < x0 ? x : x0;
        x1 = x > x1 ? x : x1;
        y0 = y < y0 ? y : y0;
        y1 = y > y1 ? y : y1;
      }
  if (x1 < 0) return Status::kEmptyMask;
  K = refit_to_box(K, x0, y0, x1, y1, size, margin);
  // Pass 2: the same view scaled and shifted onto the crop.
  s = raycast_pinhole_scalar(grid, R, t, 1.0f, K, size, size, depth, silhouette);
  if (s != Status::kOk) return s;
  for (size_t p = 0; p < px; ++p)
    if (silhouette[p] != 0) return Status::kOk;
  return Status::kEmptyMask;
}

}  // namespace hbeo::kernels
