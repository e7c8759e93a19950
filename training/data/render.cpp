#include "render.h"

#include <Eigen/Geometry>
#include <cmath>

namespace hbeo::data {
namespace {

std::array<double, 9> mul(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return c;
}

}  // namespace

std::array<double, 9> view_rotation(const ViewAngles& a) {
  const double ca = std::cos(a.azimuth), sa = std::sin(a.azimuth);
  const double ce = std::cos(a.elevation), se = std::sin(a.elevation);
  const double cr = std::cos(a.roll), sr = std::sin(a.roll);
  const std::array<double, 9> Ry{ca, 0, sa, 0, 1, 0, -sa, 0, ca};
  const std::array<double, 9> B{0, 0, -1, 0, -1, 0, -1, 0, 0};
  const std::array<double, 9> Rx{1, 0, 0, 0, ce, -se, 0, se, ce};
  const std::array<double, 9> Rz{cr, -sr, 0, sr, cr, 0, 0, 0, 1};
  return mul(Rz, mul(Rx, mul(B, Ry)));
}

void axis_angle_from_rotation(const std::array<double, 9>& R, float r[3]) {
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R[3 * i + j];
  const Eigen::AngleAxisd aa(M);  // angle in [0, pi]
  const Eigen::Vector3d v = aa.axis() * aa.angle();
  for (int k = 0; k < 3; ++k) r[k] = float(v[k]);
}

uint64_t SplitMix::next() {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SplitMix::uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }

ViewAngles sample_view(SplitMix* rng) {
  ViewAngles a;
  a.azimuth = 2.0 * kPi * rng->uniform();
  a.elevation = std::asin(2.0 * rng->uniform() - 1.0);
  // Box-Muller; 1 - u keeps the log argument in (0, 1].
  const double u1 = 1.0 - rng->uniform(), u2 = rng->uniform();
  a.roll = kRollSigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  return a;
}

void OrthoRenderer::render(const std::array<double, 9>& R, int res, double window, float* depth,
                           uint8_t* mask) const {
  // Object-frame ray direction = R^T e_z; origins = R^T (x, y, -eye).
  const float dir[3] = {float(R[6]), float(R[7]), float(R[8])};
  for (int v = 0; v < res; ++v)
    for (int u = 0; u < res; ++u) {
      const double cx = ((u + 0.5) / res - 0.5) * window;
      const double cy = ((v + 0.5) / res - 0.5) * window;
      const double cz = -kEyeDistance;
      const float org[3] = {float(R[0] * cx + R[3] * cy + R[6] * cz),
                            float(R[1] * cx + R[4] * cy + R[7] * cz),
                            float(R[2] * cx + R[5] * cy + R[8] * cz)};
      const size_t i = size_t(v) * res + u;
      float t;
      if (mesh_.first_hit(org, dir, &t)) {
        mask[i] = 1;
        depth[i] = float(double(t) - kEyeDistance + kDepthOffset);
      } else {
        mask[i] = 0;
        depth[i] = 0.0f;
      }
    }
}

}  // namespace hbeo::data
