// The lateral-mirror augmentation (training/learn/mirror.h): a view with its
// columns reversed must be, pixel for pixel, the view of the z-mirrored object
// at the mirrored pose. Checked with the runtime's own orthographic raycaster
// on random asymmetric voxel shapes and random rotations.
#include <cmath>
#include <random>
#include <vector>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"
#include "mirror.h"
#include "net.h"

#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo;
using namespace hbeo::learn;

namespace {

void random_axis_angle(std::mt19937_64* rng, float r[3]) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  double v[3] = {n(*rng), n(*rng), n(*rng)};
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double a = M_PI * std::cbrt(u(*rng));
  for (int k = 0; k < 3; ++k) r[k] = float(v[k] / len * a);
}

void to_matrix(const float r[3], float R[9]) {
  const Eigen::Vector3d v(r[0], r[1], r[2]);
  const double a = v.norm();
  const Eigen::Matrix3d M = a > 0 ? Eigen::AngleAxisd(a, v / a).toRotationMatrix()
                                  : Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[i * 3 + j] = float(M(i, j));
}

// A few random boxes, none symmetric in z on purpose.
Eigen::VectorXf random_shape(std::mt19937_64* rng, int g) {
  std::uniform_int_distribution<int> lo(0, g - 6), len(2, 5);
  Eigen::VectorXf v = Eigen::VectorXf::Zero(g * g * g);
  for (int b = 0; b < 4; ++b) {
    int x0 = lo(*rng), y0 = lo(*rng), z0 = lo(*rng) / 2;
    int dx = len(*rng), dy = len(*rng), dz = len(*rng);
    for (int z = z0; z < z0 + dz; ++z)
      for (int y = y0; y < y0 + dy; ++y)
        for (int x = x0; x < x0 + dx; ++x) v[x + g * (y + g * z)] = 1;
  }
  return v;
}

}  // namespace

TEST_CASE("mirror_axis_angle: an involution and an isometry of SO(3)", "[mirror]") {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 500; ++i) {
    float a[3], b[3], ma[3], mb[3], mma[3];
    random_axis_angle(&rng, a);
    random_axis_angle(&rng, b);
    mirror_axis_angle(a, ma);
    mirror_axis_angle(b, mb);
    mirror_axis_angle(ma, mma);
    CHECK(std::sqrt(ma[0] * ma[0] + ma[1] * ma[1] + ma[2] * ma[2]) <= float(M_PI) + 1e-5f);
    CHECK(geodesic_deg(a, mma) < 0.05);
    CHECK(std::abs(geodesic_deg(ma, mb) - geodesic_deg(a, b)) < 0.05);
  }
  // A side view (identity: the camera looks along the object's lateral z)
  // turned by t about the up axis becomes the other side, turned by pi - t:
  // F R_y(t) M = R_y(pi - t).
  const float yaw[3] = {0, 0.7f, 0};
  float m[3];
  mirror_axis_angle(yaw, m);
  CHECK(std::abs(m[0]) < 1e-6f);
  CHECK(m[1] == Approx(float(M_PI) - 0.7f).margin(1e-5));
  CHECK(std::abs(m[2]) < 1e-6f);
}

TEST_CASE("mirror_axis_angle agrees with the runtime's kernels::so3_mirror_lateral", "[mirror]") {
  // The training labels (double precision, Eigen) and the runtime's test-time
  // mirror (float kernels) must map a pose to the same mirrored pose.
  std::mt19937_64 rng(19);
  for (int i = 0; i < 2000; ++i) {
    float r[3], a[3], b[3];
    random_axis_angle(&rng, r);
    mirror_axis_angle(r, a);
    kernels::so3_mirror_lateral(r, b);
    INFO("trial " << i);
    CHECK(geodesic_deg(a, b) < 1e-3);
  }
}

TEST_CASE("mirror_voxels_z twice is the identity", "[mirror]") {
  std::mt19937_64 rng(3);
  const Eigen::VectorXf v = random_shape(&rng, 16);
  const Eigen::VectorXf m = mirror_voxels_z(v, 16);
  CHECK(m.sum() == v.sum());
  CHECK((m - v).cwiseAbs().sum() > 0);  // the shape is not symmetric
  CHECK(mirror_voxels_z(m, 16) == v);
}

TEST_CASE("reversed columns = the z-mirrored object at the mirrored pose", "[mirror]") {
  constexpr int g = 32, size = 64;
  std::mt19937_64 rng(11);
  int total = 0, differ = 0, differ_unmirrored = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXf v = random_shape(&rng, g), m = mirror_voxels_z(v, g);
    std::vector<uint8_t> ov(v.size()), om(m.size());
    for (int i = 0; i < v.size(); ++i) ov[i] = v[i] > 0.5f, om[i] = m[i] > 0.5f;
    static kernels::VoxelGrid gv, gm;
    REQUIRE(kernels::voxel_grid_build_u8(ov.data(), g, &gv) == Status::kOk);
    REQUIRE(kernels::voxel_grid_build_u8(om.data(), g, &gm) == Status::kOk);
    float r[3], rm[3], R[9], Rm[9];
    random_axis_angle(&rng, r);
    mirror_axis_angle(r, rm);
    to_matrix(r, R);
    to_matrix(rm, Rm);
    std::vector<float> d(size * size), dm(size * size);
    std::vector<uint8_t> s(size * size), sm(size * size);
    REQUIRE(kernels::raycast_ortho_fitted(gv, R, size, 0.1f, d.data(), s.data(), nullptr) ==
            Status::kOk);
    // Control: the mirrored object at the original pose.
    std::vector<uint8_t> sc(size * size);
    REQUIRE(kernels::raycast_ortho_fitted(gm, R, size, 0.1f, nullptr, sc.data(), nullptr) ==
            Status::kOk);
    REQUIRE(kernels::raycast_ortho_fitted(gm, Rm, size, 0.1f, dm.data(), sm.data(), nullptr) ==
            Status::kOk);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const int p = y * size + x, q = y * size + (size - 1 - x);
        ++total;
        differ_unmirrored += s[p] != sc[q];
        if (s[p] != sm[q]) {
          ++differ;
        } else if (s[p]) {
          // Depth is relative to the fitted crop; the same up to rounding.
          CHECK(std::abs(d[p] - dm[q]) < 1e-3f);
        }
      }
  }
  // Rays that graze a voxel edge may round either way; nothing else differs.
  CHECK(differ <= total / 500);
  // The control does not match: the check can fail.
  CHECK(differ_unmirrored > total / 50);
  INFO("differ " << differ << " control " << differ_unmirrored << " of " << total);
}
