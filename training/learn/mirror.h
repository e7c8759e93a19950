// Lateral-mirror augmentation. Reversing the columns of a view is exactly the
// view of the object mirrored across its canonical XY plane (z -> -z, the
// lateral axis: DESIGN.md frames) at the pose
//     R' = F R M,   F = diag(-1, 1, 1) (camera x), M = diag(1, 1, -1) (object z),
// a proper rotation (det F det M = 1): for p' = M p, R' p' = F R p, the
// original camera point with its x negated, which an orthographic camera, or
// a pinhole camera whose principal point is the crop centre, images at the
// mirrored column with the same depth. (An off-centre sensor crop lies on the
// real image plane, tilted against the virtual camera of its label; there it
// holds up to that tilt, which the label already neglects.)
// Cars, planes, sofas and chairs are near-symmetric under M, so the mirrored
// object is another plausible object of its class. Host only.
#pragma once
#include <Eigen/Dense>

namespace hbeo::learn {

// r' = log(F exp(r) M), |r'| <= pi, in double precision: the labels the
// committed models were trained with (scripts/train-default replays them), so
// it stays beside the runtime's float kernels::so3_mirror_lateral; a test
// checks the two agree.
void mirror_axis_angle(const float r[3], float out[3]);

// The voxel vector (index x + g(y + g z)) of the object mirrored in z.
Eigen::VectorXf mirror_voxels_z(const Eigen::VectorXf& v, int grid);

// The image side is hbeo::kernels::mirror_columns_f32 (kernels/adapter.h),
// shared with the runtime's test-time mirror.

}  // namespace hbeo::learn
