// Embree renderer, view distribution and pose conventions
// (training/data/render.h), and agreement of the rendered training crop with
// the runtime's voxel raycaster on the voxelized shape.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <random>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/raycast.h"
#include "pipeline.h"
#include "procedural.h"
#include "render.h"
#include "voxelize.h"

using namespace hbeo::data;
namespace hk = hbeo::kernels;

namespace {

std::array<double, 3> apply(const std::array<double, 9>& R, double x, double y, double z) {
  return {R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z, R[6] * x + R[7] * y + R[8] * z};
}

std::array<double, 9> rodrigues(const float r[3]) {
  const double th = std::sqrt(double(r[0]) * r[0] + double(r[1]) * r[1] + double(r[2]) * r[2]);
  if (th < 1e-12) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double x = r[0] / th, y = r[1] / th, z = r[2] / th, c = std::cos(th), s = std::sin(th), C = 1 - c;
  return {c + x * x * C,     x * y * C - z * s, x * z * C + y * s, y * x * C + z * s, c + y * y * C,
          y * z * C - x * s, z * x * C - y * s, z * y * C + x * s, c + z * z * C};
}

}  // namespace

TEST_CASE("render: view rotation conventions at zero angles", "[render]") {
  const auto R = view_rotation({0, 0, 0});
  // Object front (+X) faces the camera (-Z_cam), object up (+Y) is image up (-Y_cam).
  const auto f = apply(R, 1, 0, 0), u = apply(R, 0, 1, 0);
  CHECK(f[2] == Approx(-1));
  CHECK(u[1] == Approx(-1));
  // Positive elevation shows the top: object up tilts towards the camera.
  const auto Re = view_rotation({0, 0.3, 0});
  CHECK(apply(Re, 0, 1, 0)[2] < -0.2);
}

TEST_CASE("render: rotations are proper and axis-angle round-trips", "[render]") {
  SplitMix rng{42};
  for (int i = 0; i < 5000; ++i) {
    ViewAngles a = sample_view(&rng);
    if (i % 10 == 0) a.roll = kPi - 1e-7 * (i % 7);  // near-pi rotations too
    const auto R = view_rotation(a);
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += R[3 * p + k] * R[3 * q + k];
        REQUIRE(std::fabs(d - (p == q)) < 1e-12);
      }
    float r[3];
    axis_angle_from_rotation(R, r);
    const double n = std::sqrt(double(r[0]) * r[0] + double(r[1]) * r[1] + double(r[2]) * r[2]);
    REQUIRE(n <= kPi + 1e-6);
    const auto Q = rodrigues(r);
    for (int k = 0; k < 9; ++k) REQUIRE(std::fabs(Q[k] - R[k]) < 2e-6);
  }
}

TEST_CASE("render: view distribution follows the paper's footnote", "[render]") {
  SplitMix rng{7};
  const int n = 200000;
  int roll_in = 0, el_up = 0, az_front = 0, el_high = 0;
  for (int i = 0; i < n; ++i) {
    const ViewAngles a = sample_view(&rng);
    REQUIRE(a.azimuth >= 0);
    REQUIRE(a.azimuth < 2 * kPi);
    REQUIRE(std::fabs(a.elevation) <= kPi / 2);
    roll_in += std::fabs(a.roll) <= 25.0 * kPi / 180;
    el_up += a.elevation > 0;
    el_high += std::sin(a.elevation) > 0.5;  // uniform on the sphere: P = 1/4
    az_front += a.azimuth < kPi / 2;
  }
  // Binomial standard errors are <= 0.0011 at n = 200000; 5 sigma bounds.
  CHECK(std::fabs(roll_in / double(n) - 0.99) < 0.0015);
  CHECK(std::fabs(el_up / double(n) - 0.5) < 0.0056);
  CHECK(std::fabs(el_high / double(n) - 0.25) < 0.005);
  CHECK(std::fabs(az_front / double(n) - 0.25) < 0.005);
}

TEST_CASE("render: a box seen head-on is exact in silhouette and depth", "[render]") {
  Mesh m;
  add_box(&m, 0, 0, 0, 0.3, 0.2, 0.25);
  OrthoRenderer r;
  std::string err;
  REQUIRE(r.set_mesh(m, &err));
  const int res = 101;
  const double win = 1.8;
  std::vector<float> depth(size_t(res) * res);
  std::vector<uint8_t> mask(size_t(res) * res);
  const auto R = view_rotation({0, 0, 0});
  r.render(R, res, win, depth.data(), mask.data());
  // Camera x = -object z (object +Z is image left), camera y = -object y.
  for (int v = 0; v < res; ++v)
    for (int u = 0; u < res; ++u) {
      const double cx = ((u + 0.5) / res - 0.5) * win, cy = ((v + 0.5) / res - 0.5) * win;
      const bool in = std::fabs(cx) < 0.25 && std::fabs(cy) < 0.2;
      if (std::fabs(std::fabs(cx) - 0.25) < 1e-4 || std::fabs(std::fabs(cy) - 0.2) < 1e-4) continue;
      const size_t i = size_t(v) * res + u;
      REQUIRE(mask[i] == in);
      if (in) REQUIRE(depth[i] == Approx(OrthoRenderer::kDepthOffset - 0.3).margin(1e-5));
      else REQUIRE(depth[i] == 0.0f);
    }
  // Empty mesh is refused.
  OrthoRenderer e;
  CHECK_FALSE(e.set_mesh(Mesh{}, &err));
}

TEST_CASE("render: training crop silhouette agrees with the runtime voxel raycaster", "[render]") {
  // Embree on the mesh -> adapt_view, against raycast_ortho_fitted on the
  // 32^3 voxelization of the same mesh. Both fit the crop to the silhouette's
  // bounding box with one rule; the voxels are coarser (conservative by up to
  // a voxel), so the tolerance is a pixel fraction: XOR / union.
  BuildOptions o;
  const int g = o.grid, crop = o.crop, res = o.render_res;
  auto grid = std::make_unique<hk::VoxelGrid>();
  std::vector<float> depth(size_t(res) * res), cdepth(size_t(crop) * crop);
  std::vector<uint8_t> mask(size_t(res) * res), cmask(size_t(crop) * crop), sil(size_t(crop) * crop);
  SplitMix shapes{99};
  double worst = 0, sum = 0;
  int n = 0;
  const char* classes[] = {"car", "airplane", "sofa", "chair", "sphere", "box"};
  // Per-class bounds on the mean XOR/union (measured: car 0.077, airplane
  // 0.26, sofa 0.073, chair 0.19, sphere 0.039, box 0.057): thin parts (wings
  // seen edge-on, chair legs) thicken to a whole voxel, 2 crop pixels.
  const double mean_bound[] = {0.12, 0.35, 0.12, 0.28, 0.06, 0.08};
  for (int ci = 0; ci < 6; ++ci) {
    const char* cls = classes[ci];
    double csum = 0;
    int cn = 0;
    for (int s = 0; s < 4; ++s) {
      Mesh m;
      std::string err;
      if (std::string(cls) == "sphere") add_ellipsoid(&m, 0, 0, 0, 0.5, 0.4, 0.3, 48, 24);
      else if (std::string(cls) == "box") add_box(&m, 0, 0, 0, 0.5, 0.3 - 0.05 * s, 0.2);
      else REQUIRE(generate_shape(cls, &shapes, &m, &err));
      double ext[3];
      REQUIRE(normalize_canonical(&m, ext, &err));
      std::vector<uint8_t> occ;
      REQUIRE(voxelize_solid(m, g, &occ, nullptr, &err));
      REQUIRE(hk::voxel_grid_build_u8(occ.data(), g, grid.get()) == hbeo::Status::kOk);
      OrthoRenderer ren;
      REQUIRE(ren.set_mesh(m, &err));
      SplitMix views{uint64_t(1000 + s)};
      for (int k = 0; k < 12; ++k) {
        const auto R = view_rotation(sample_view(&views));
        ren.render(R, res, o.window, depth.data(), mask.data());
        hk::DepthImage img;
        img.width = res;
        img.height = res;
        img.depth_m = depth.data();
        img.mask = mask.data();
        const hk::Camera cam{float(res / o.window), float(res / o.window), 0, 0, 1};
        hk::AdapterParams ap;
        ap.crop = crop;
        ap.margin = o.margin;
        hk::AdapterInfo info;
        if (hk::adapt_view(img, cam, ap, cdepth.data(), cmask.data(), &info) != hbeo::Status::kOk) continue;
        float Rf[9];
        for (int q = 0; q < 9; ++q) Rf[q] = float(R[q]);
        hk::OrthoFit fit;
        REQUIRE(hk::raycast_ortho_fitted(*grid, Rf, crop, o.margin, nullptr, sil.data(), &fit) == hbeo::Status::kOk);
        int x = 0, u = 0;
        for (size_t i = 0; i < sil.size(); ++i) {
          x += (cmask[i] != 0) != (sil[i] != 0);
          u += (cmask[i] != 0) || (sil[i] != 0);
        }
        const double f = double(x) / std::max(1, u);
        INFO(cls << " shape " << s << " view " << k << " xor/union " << f);
        CHECK(f < 0.6);
        worst = std::max(worst, f);
        sum += f;
        csum += f;
        ++n;
        ++cn;
      }
    }
    WARN(cls << ": mean xor/union " << csum / cn << " over " << cn << " views");
    CHECK(csum / cn < mean_bound[ci]);
  }
  INFO("mean xor/union " << sum / n << " worst " << worst << " over " << n);
  CHECK(n >= 280);
  CHECK(sum / n < 0.15);
  WARN("silhouette xor/union: mean " << sum / n << ", worst " << worst << " over " << n << " views");
}
