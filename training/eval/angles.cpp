#include "angles.h"

#include <array>
#include <cmath>

#include "render.h"

namespace hbeo::eval {

Angles view_angles_from_rotation(const double R[9]) {
  // Third row of R is R^T e_z.
  const double cx = -R[6], cy = -R[7], cz = -R[8];
  Angles a;
  a.azimuth = std::atan2(cz, cx);
  if (a.azimuth < 0) a.azimuth += 2.0 * data::kPi;
  if (a.azimuth >= 2.0 * data::kPi) a.azimuth -= 2.0 * data::kPi;
  a.elevation = std::atan2(cy, std::hypot(cx, cz));
  const std::array<double, 9> M = data::view_rotation({a.azimuth, a.elevation, 0.0});
  // Rz = R M^T: only its first column is needed.
  const double c0 = R[0] * M[0] + R[1] * M[1] + R[2] * M[2];
  const double s0 = R[3] * M[0] + R[4] * M[1] + R[5] * M[2];
  a.roll = std::atan2(s0, c0);
  return a;
}

Angles view_angles_from_rotation(const float R[9]) {
  double d[9];
  for (int i = 0; i < 9; ++i) d[i] = R[i];
  return view_angles_from_rotation(d);
}

}  // namespace hbeo::eval
