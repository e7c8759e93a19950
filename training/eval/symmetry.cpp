#include "symmetry.h"

#include <algorithm>
#include <cmath>

namespace hbeo::eval {

namespace {

constexpr double kPi = 3.14159265358979323846;
using M3 = std::array<double, 9>;

M3 mul(const M3& A, const M3& B) {
  M3 C{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[i * 3 + j] = A[i * 3] * B[j] + A[i * 3 + 1] * B[3 + j] + A[i * 3 + 2] * B[6 + j];
  return C;
}

M3 mul_tn(const double* A, const double* B) {  // A^T B
  M3 C{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[i * 3 + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
  return C;
}

// Angle of a rotation matrix, robust at both ends: atan2(sin, cos) with
// sin from the skew part and cos from the trace.
double angle_of(const M3& M) {
  const double sx = M[7] - M[5], sy = M[2] - M[6], sz = M[3] - M[1];
  const double s = 0.5 * std::sqrt(sx * sx + sy * sy + sz * sz);
  const double c = 0.5 * (M[0] + M[4] + M[8] - 1.0);
  return std::atan2(s, c);
}

}  // namespace

M3 rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
M3 rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
M3 rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

const char* sym_group_name(SymGroup g) {
  switch (g) {
    case SymGroup::kNone: return "none";
    case SymGroup::kC2Up: return "C2 up";
    case SymGroup::kC4Up: return "C4 up";
    case SymGroup::kCinfUp: return "continuous up";
    case SymGroup::kC2Front: return "C2 front";
    case SymGroup::kC2Side: return "C2 side";
    case SymGroup::kD2: return "D2";
    case SymGroup::kD4: return "D4";
    case SymGroup::kDinfUp: return "continuous up + flip";
  }
  return "?";
}

double rotated_iou(const std::vector<uint8_t>& occ, int g, const M3& R) {
  // Target voxel centre p; the rotated copy is occupied where occ is at R^T p.
  const double h = 0.5 * (g - 1);
  long inter = 0, uni = 0;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const double px = x - h, py = y - h, pz = z - h;
        const double qx = R[0] * px + R[3] * py + R[6] * pz + h;
        const double qy = R[1] * px + R[4] * py + R[7] * pz + h;
        const double qz = R[2] * px + R[5] * py + R[8] * pz + h;
        const long ix = std::lround(qx), iy = std::lround(qy), iz = std::lround(qz);
        const bool b = ix >= 0 && iy >= 0 && iz >= 0 && ix < g && iy < g && iz < g &&
                       occ[size_t(ix + g * (iy + g * iz))];
        const bool a = occ[size_t(x + g * (y + g * z))] != 0;
        inter += a && b;
        uni += a || b;
      }
  return uni == 0 ? 1.0 : double(inter) / double(uni);
}

Symmetry detect_symmetry(const std::vector<uint8_t>& occ, int g) {
  Symmetry s;
  if (g <= 0 || occ.size() != size_t(g) * g * g) return s;
  if (std::none_of(occ.begin(), occ.end(), [](uint8_t v) { return v != 0; })) return s;
  s.detected = true;
  s.iou_up180 = rotated_iou(occ, g, rot_y(kPi));
  s.iou_up90 = rotated_iou(occ, g, rot_y(0.5 * kPi));
  s.iou_up_min = 1.0;
  for (int d = kSymContinuousStepDeg; d <= 180; d += kSymContinuousStepDeg)
    s.iou_up_min = std::min(s.iou_up_min, d == 90 ? s.iou_up90 : d == 180 ? s.iou_up180
                                                  : rotated_iou(occ, g, rot_y(d * kPi / 180.0)));
  s.iou_front180 = rotated_iou(occ, g, rot_x(kPi));
  s.iou_side180 = rotated_iou(occ, g, rot_z(kPi));
  const bool cont = s.iou_up_min >= kSymIouContinuous && s.iou_up180 >= kSymIouDiscrete;
  const bool c2 = s.iou_up180 >= kSymIouDiscrete;
  const bool c4 = c2 && s.iou_up90 >= kSymIouDiscrete;
  const bool fx = s.iou_front180 >= kSymIouDiscrete, fz = s.iou_side180 >= kSymIouDiscrete;
  const bool flip = fx || fz;
  if (cont)
    s.group = flip ? SymGroup::kDinfUp : SymGroup::kCinfUp;
  else if (c4)
    s.group = flip ? SymGroup::kD4 : SymGroup::kC4Up;
  else if (c2)
    s.group = flip ? SymGroup::kD2 : SymGroup::kC2Up;
  else if (fx && fz)
    s.group = SymGroup::kD2;  // both flips imply the turn about up (Ry(pi) = Rx(pi) Rz(pi))
  else if (fx)
    s.group = SymGroup::kC2Front;
  else if (fz)
    s.group = SymGroup::kC2Side;
  return s;
}

std::vector<M3> sym_elements(SymGroup g, bool* continuous_up) {
  const M3 I = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const M3 Ry2 = {-1, 0, 0, 0, 1, 0, 0, 0, -1}, Rx2 = {1, 0, 0, 0, -1, 0, 0, 0, -1},
           Rz2 = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  const M3 Ry1 = {0, 0, 1, 0, 1, 0, -1, 0, 0}, Ry3 = {0, 0, -1, 0, 1, 0, 1, 0, 0};
  *continuous_up = g == SymGroup::kCinfUp || g == SymGroup::kDinfUp;
  switch (g) {
    case SymGroup::kNone:
    case SymGroup::kCinfUp: return {I};
    case SymGroup::kC2Up: return {I, Ry2};
    case SymGroup::kC4Up: return {I, Ry1, Ry2, Ry3};
    case SymGroup::kC2Front: return {I, Rx2};
    case SymGroup::kC2Side: return {I, Rz2};
    case SymGroup::kD2: return {I, Ry2, Rx2, Rz2};
    case SymGroup::kD4: {
      std::vector<M3> e = {I, Ry1, Ry2, Ry3};
      for (int i = 0; i < 4; ++i) e.push_back(mul(e[size_t(i)], Rx2));
      return e;
    }
    case SymGroup::kDinfUp: return {I, Rx2};
  }
  return {I};
}

double geodesic_deg(const double A[9], const double B[9]) {
  return angle_of(mul_tn(A, B)) * 180.0 / kPi;
}

double sym_geodesic_deg(const double R_est[9], const double R_true[9], SymGroup g) {
  bool cont = false;
  const std::vector<M3> els = sym_elements(g, &cont);
  M3 T;
  std::copy(R_true, R_true + 9, T.begin());
  const M3 D = mul_tn(R_est, T.data());  // R_est^T R_true
  double best = 1e9;
  for (const M3& e : els) {
    M3 M = mul(D, e);
    if (cont) M = mul(M, rot_y(std::atan2(M[6] - M[2], M[0] + M[8])));
    best = std::min(best, angle_of(M));
  }
  return best * 180.0 / kPi;
}

double sym_geodesic_deg(const float R_est[9], const float R_true[9], SymGroup g) {
  double a[9], b[9];
  for (int i = 0; i < 9; ++i) {
    a[i] = R_est[i];
    b[i] = R_true[i];
  }
  return sym_geodesic_deg(a, b, g);
}

}  // namespace hbeo::eval
