// The sensor track's frames: an off-centre pinhole view, cropped by the
// adapter, must look like an orthographic view at ray_R^T R (the pose the
// network sees), which is why the evaluation compares ray_R * R_crop with the
// true camera-frame R.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include <memory>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/raycast.h"
#include "procedural.h"
#include "voxelize.h"
#include "render.h"
#include "sensor.h"

using namespace hbeo;

namespace {

double iou(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int i = 0, u = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    i += a[k] && b[k];
    u += a[k] || b[k];
  }
  return u ? double(i) / u : 0.0;
}

std::vector<uint8_t> ortho_crop(const data::OrthoRenderer& ren, const std::array<double, 9>& R) {
  const int res = 160, crop = 64;
  std::vector<float> depth(res * res), cd(crop * crop);
  std::vector<uint8_t> mask(res * res), cm(crop * crop);
  ren.render(R, res, 1.8, depth.data(), mask.data());
  kernels::DepthImage img;
  img.width = img.height = res;
  img.depth_m = depth.data();
  img.mask = mask.data();
  const kernels::Camera cam{float(res / 1.8), float(res / 1.8), 0, 0, 1};
  kernels::AdapterInfo info;
  REQUIRE(kernels::adapt_view(img, cam, kernels::AdapterParams{}, cd.data(), cm.data(), &info) ==
          Status::kOk);
  return cm;
}

}  // namespace

TEST_CASE("off-centre pinhole crops match the orthographic view at ray_R^T R", "[frames]") {
  data::Mesh car;
  data::SplitMix g{21};
  std::string err;
  REQUIRE(data::generate_shape("car", &g, &car, &err));
  double ext[3];
  REQUIRE(data::normalize_canonical(&car, ext, &err));  // 1 m long: metric scale 1
  data::OrthoRenderer ortho;
  REQUIRE(ortho.set_mesh(car, &err));
  data::PinholeRenderer pin;
  REQUIRE(pin.set_mesh(car, &err));
  data::SensorParams p;
  std::vector<float> depth(size_t(p.width) * p.height), cd(64 * 64);
  std::vector<uint8_t> mask(depth.size()), cm(64 * 64);
  const kernels::Camera cam{float(p.fx), float(p.fy), float(p.cx), float(p.cy), 0};
  data::SplitMix rng{5};
  int better = 0, n = 0;
  for (int i = 0; i < 12; ++i) {
    data::ViewAngles a = data::sample_view(&rng);
    const auto R = data::view_rotation(a);
    // About 23 degrees off the optical axis, towards a different corner each time.
    const double sx = (i & 1) ? 1 : -1, sy = (i & 2) ? 1 : -1;
    const double t[3] = {sx * 1.7, sy * 1.0, 5.0};
    pin.render(p, R.data(), t, depth.data(), mask.data());
    kernels::DepthImage img;
    img.width = p.width;
    img.height = p.height;
    img.depth_m = depth.data();
    img.mask = mask.data();
    kernels::AdapterInfo info;
    REQUIRE(kernels::adapt_view(img, cam, kernels::AdapterParams{}, cd.data(), cm.data(), &info) ==
            Status::kOk);
    // R_crop = ray_R^T R (ray_R: crop frame -> real camera).
    std::array<double, 9> Rc{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) Rc[3 * r + c] += double(info.ray_R[3 * k + r]) * R[3 * k + c];
    // The two wrong readings: no correction, and the correction the other way.
    std::array<double, 9> Rw{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) Rw[3 * r + c] += double(info.ray_R[3 * r + k]) * R[3 * k + c];
    const double right = iou(cm, ortho_crop(ortho, Rc));
    const double naive = iou(cm, ortho_crop(ortho, R));
    const double other = iou(cm, ortho_crop(ortho, Rw));
    INFO("view " << i << ": IoU with ray_R^T R " << right << ", with R " << naive
                 << ", with ray_R R " << other);
    // Perspective at 5 m still differs a little from the orthographic view.
    CHECK(right > 0.85);
    CHECK(right > other);
    better += right > naive;
    ++n;
  }
  CHECK(better >= n - 1);
}

TEST_CASE("the runtime's raycast of the true shape at R matches the data renderer at R",
          "[frames]") {
  // The posterior scores candidates by raycasting the predicted shape at R;
  // the truth comes from the data pipeline's renderer at R. Both must mean
  // the same R, or the SDF prior would pull towards the wrong pose.
  data::Mesh car;
  data::SplitMix g{33};
  std::string err;
  REQUIRE(data::generate_shape("car", &g, &car, &err));
  double ext[3];
  REQUIRE(data::normalize_canonical(&car, ext, &err));
  data::OrthoRenderer ortho;
  REQUIRE(ortho.set_mesh(car, &err));
  std::vector<uint8_t> occ;
  data::VoxelStats vs;
  REQUIRE(data::voxelize_solid(car, 32, &occ, &vs, &err));
  auto grid = std::make_unique<kernels::VoxelGrid>();
  REQUIRE(kernels::voxel_grid_build_u8(occ.data(), 32, grid.get()) == Status::kOk);
  data::SplitMix rng{8};
  const std::array<double, 9> B = data::view_rotation({0, 0, 0});
  double sum_right = 0, sum_t = 0, sum_b = 0;
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    const auto R = data::view_rotation(data::sample_view(&rng));
    auto sil = [&](const std::array<double, 9>& M) {
      float Rf[9];
      for (int k = 0; k < 9; ++k) Rf[k] = float(M[k]);
      std::vector<uint8_t> s(64 * 64);
      kernels::OrthoFit fit{};
      REQUIRE(kernels::raycast_ortho_fitted(*grid, Rf, 64, 0.1f, nullptr, s.data(), &fit) ==
              Status::kOk);
      return s;
    };
    std::array<double, 9> Rt{}, RB{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        Rt[3 * r + c] = R[3 * c + r];
        for (int k = 0; k < 3; ++k) RB[3 * r + c] += R[3 * r + k] * B[3 * k + c];
      }
    const auto truth = ortho_crop(ortho, R);
    const double right = iou(truth, sil(R));
    INFO("view " << i << " IoU " << right);
    CHECK(right > 0.8);  // 32^3 voxels against the mesh
    sum_right += right;
    sum_t += iou(truth, sil(Rt));
    sum_b += iou(truth, sil(RB));
  }
  // On average far better than the transposed pose or one more B turn.
  CHECK(sum_right / n > sum_t / n + 0.1);
  CHECK(sum_right / n > sum_b / n + 0.1);
}
