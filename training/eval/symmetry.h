// Rotation symmetry of an evaluated object, detected from its own voxels in
// the canonical frame (+X front, +Y up, +Z = X × Y; centred on the AABB,
// mesh.h normalize_canonical), and the symmetry-aware pose error.
//
// Frames: R maps object coordinates to camera coordinates. If g (object
// frame) maps the shape onto itself, the camera sees {R x : x in S} =
// {R g x : x in S}, so the truths R_true and R_true g give the same image;
// the symmetry-aware error is min over g in G of angle(R_est^T R_true g).
// It is invariant under R_est -> R_est h (h in G) because the geodesic angle
// is invariant under conjugation: angle(h^T M g) = angle(M g h^T).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace hbeo::eval {

enum class SymGroup : int {
  kNone = 0,
  kC2Up,     // 180° about +Y (the up axis)
  kC4Up,     // 90° about +Y
  kCinfUp,   // every rotation about +Y (round)
  kC2Front,  // 180° about +X (the front axis)
  kC2Side,   // 180° about +Z (the side axis)
  kD2,       // 180° about each of X, Y, Z (a box)
  kD4,       // C4 about Y with the 180° flips about X and Z
  kDinfUp,   // continuous about Y with the 180° flip about X (a cylinder)
};
const char* sym_group_name(SymGroup g);  // "none", "C2 up", ...

// Detection thresholds (docs/eval.md, "Symmetry-aware error"): IoU of the
// occupancy with its rotated copy.
constexpr double kSymIouDiscrete = 0.90;    // 90° / 180° turns (exact voxel permutations)
constexpr double kSymIouContinuous = 0.85;  // every kSymContinuousStepDeg about +Y (resampled)
constexpr int kSymContinuousStepDeg = 15;   // angles 15°, 30°, ..., 180°

struct Symmetry {
  SymGroup group = SymGroup::kNone;
  bool detected = false;  // false: no voxels (group none by default)
  // IoU with the copy turned 180° / 90° about up, the least IoU over the
  // continuous angles about up, and 180° about the front (X) / side (Z) axis.
  double iou_up180 = -1, iou_up90 = -1, iou_up_min = -1, iou_front180 = -1, iou_side180 = -1;
};

// IoU of a g^3 occupancy grid (voxel (x, y, z) at x + g*(y + g*z), covering
// [-0.5, 0.5]^3, voxelize.h) with its copy rotated by R (row-major, about
// the grid centre; nearest-voxel resampling, exact for quarter turns about
// the axes). 1 for an empty grid.
double rotated_iou(const std::vector<uint8_t>& occ, int g, const std::array<double, 9>& R);
Symmetry detect_symmetry(const std::vector<uint8_t>& occ, int g);

// The group's finite elements (identity first) and whether each is also
// composed with every rotation about +Y (the continuous groups).
std::vector<std::array<double, 9>> sym_elements(SymGroup g, bool* continuous_up);

// min over g in G of the geodesic angle (degrees) between R_est and
// R_true g. For the continuous groups the best rotation about +Y is in
// closed form: trace(M Ry(t)) = (M00 + M22) cos t + (M20 - M02) sin t + M11
// is largest at t = atan2(M20 - M02, M00 + M22).
double sym_geodesic_deg(const double R_est[9], const double R_true[9], SymGroup g);
double sym_geodesic_deg(const float R_est[9], const float R_true[9], SymGroup g);
// The plain geodesic angle (degrees), in the same arithmetic.
double geodesic_deg(const double A[9], const double B[9]);

std::array<double, 9> rot_y(double a);  // about +Y (radians)
std::array<double, 9> rot_x(double a);
std::array<double, 9> rot_z(double a);

}  // namespace hbeo::eval
