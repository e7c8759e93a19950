#include "mirror.h"

#include <cmath>

namespace hbeo::learn {

void mirror_axis_angle(const float r[3], float out[3]) {
  const Eigen::Vector3d v(r[0], r[1], r[2]);
  const double a = v.norm();
  const Eigen::Matrix3d R =
      a > 0 ? Eigen::AngleAxisd(a, v / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d F = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  const Eigen::Matrix3d M = Eigen::Vector3d(1, 1, -1).asDiagonal();
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(F * R * M));
  Eigen::Vector3d w = aa.axis() * aa.angle();
  if (aa.angle() > M_PI) w = aa.axis() * (aa.angle() - 2 * M_PI);
  for (int k = 0; k < 3; ++k) out[k] = float(w[k]);
}

Eigen::VectorXf mirror_voxels_z(const Eigen::VectorXf& v, int g) {
  Eigen::VectorXf m(v.size());
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) m[x + g * (y + g * (g - 1 - z))] = v[x + g * (y + g * z)];
  return m;
}

}  // namespace hbeo::learn
