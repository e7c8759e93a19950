// Helpers shared by the raycaster and its brute-force reference, so both
// evaluate the same float expressions (the fitted box must match bit for bit).
#pragma once
#include <cstdint>

#include "hbeo/kernels/raycast.h"

namespace hbeo::kernels::raycast_detail {

inline float absf(float x) { return x < 0.0f ? -x : x; }
inline float minf(float a, float b) { return b < a ? b : a; }
inline float maxf(float a, float b) { return b > a ? b : a; }
// NaN fails both comparisons, so it is caught here too.
inline bool finitef(float x) { return x - x == 0.0f; }

// Voxel centre along one axis, object units: (i + 0.5) / g - 0.5.
inline float voxel_centre(int i, int g) {
  return (static_cast<float>(i) + 0.5f) / static_cast<float>(g) - 0.5f;
}

// Camera x (row 0) or y (row 1) of a voxel centre, in one fixed order.
inline float project_row(const float* r, float cx, float cy, float cz) {
  return r[0] * cx + r[1] * cy + r[2] * cz;
}

// Half-extent of a cube of edge h projected on a unit row r: h/2 (|r0|+|r1|+|r2|).
inline float cube_half_extent(const float* r, float h) {
  return 0.5f * h * (absf(r[0]) + absf(r[1]) + absf(r[2]));
}

inline bool grid_valid(const VoxelGrid& grid) {
  return grid.g >= kBrick && grid.g <= kMaxGrid && grid.g % kBrick == 0;
}

inline bool rotation_finite(const float* R) {
  for (int i = 0; i < 9; ++i)
    if (!finitef(R[i])) return false;
  return true;
}

// Square crop fitted to the projected box: adapter.h's rule, object units.
inline void fit_from_box(float xmin, float xmax, float ymin, float ymax,
                         float margin, OrthoFit* fit) {
  const float w = xmax - xmin, h = ymax - ymin;
  fit->center[0] = 0.5f * (xmin + xmax);
  fit->center[1] = 0.5f * (ymin + ymax);
  fit->side = maxf(w, h) * (1.0f + 2.0f * margin);
}

// Camera coordinate seen by pixel index k of a fitted crop.
inline float crop_coord(const OrthoFit& fit, int axis, int k, int size) {
  return fit.center[axis] +
         ((static_cast<float>(k) + 0.5f) / static_cast<float>(size) - 0.5f) *
             fit.side;
}

// Argument checks of raycast_pinhole, shared by the fast path and the
// reference so both refuse exactly the same calls.
inline Status check_pinhole_args(const VoxelGrid& grid, const float* R, const float* t,
                                 float scale, const Intrinsics& K, int width, int height,
                                 const uint8_t* silhouette) {
  if (!R || !t || !silhouette || !grid_valid(grid))
    return Status::kInvalidArgument;
  if (width <= 0 || height <= 0 || !rotation_finite(R))
    return Status::kInvalidArgument;
  if (!finitef(scale) || !(scale > 0.0f) || !finitef(K.fx) || !finitef(K.fy) ||
      !finitef(K.cx) || !finitef(K.cy) || K.fx == 0.0f || K.fy == 0.0f ||
      !finitef(t[0]) || !finitef(t[1]) || !finitef(t[2]))
    return Status::kInvalidArgument;
  if (width > kRaycastMaxDim || height > kRaycastMaxDim)
    return Status::kSizeTooLarge;
  return Status::kOk;
}

}  // namespace hbeo::kernels::raycast_detail
