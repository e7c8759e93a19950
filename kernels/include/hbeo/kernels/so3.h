// SO(3) helpers on plain float arrays. Matrices are row-major 3x3 (R[3*r+c]).
// A pose R maps object coordinates to camera coordinates: p_cam = R p_obj.
// Invariants: functions returning rotations return orthonormal matrices up to
// float rounding; axis-angle vectors r have |r| in [0, pi] when produced here.
#pragma once

namespace hbeo::kernels {

// Rodrigues; uses a Taylor branch for |r| < 1e-4.
void so3_exp(const float r[3], float R[9]);
// Inverse of so3_exp; |r| in [0, pi]. Stable near 0 and near pi.
void so3_log(const float R[9], float r[3]);
void so3_mul(const float A[9], const float B[9], float AB[9]);
void so3_transpose(const float A[9], float At[9]);
void so3_apply(const float R[9], const float p[3], float out[3]);
// Geodesic angle arccos((tr(A^T B) - 1) / 2) in degrees, in [0, 180].
float so3_geodesic_deg(const float A[9], const float B[9]);
void quat_to_matrix(const float q[4], float R[9]);  // q = (w, x, y, z), unit
void matrix_to_quat(const float R[9], float q[4]);  // w >= 0
// Wraps any axis-angle vector to the equivalent one with |r| <= pi.
void so3_wrap(const float r[3], float out[3]);
// The lateral mirror of a pose: log(F exp(r) M), F = diag(-1, 1, 1) (camera x),
// M = diag(1, 1, -1) (object z). The pose at which a view with its columns
// reversed (mirror_columns_f32) shows the object mirrored in z. An
// involution up to rounding; keeps the Haar measure.
void so3_mirror_lateral(const float r[3], float out[3]);

}  // namespace hbeo::kernels
