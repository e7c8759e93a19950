// The sensor track's noise model and pinhole renderer.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <memory>

#include "hbeo/kernels/raycast.h"
#include "mesh.h"
#include "procedural.h"
#include "render.h"
#include "sensor.h"
#include "voxelize.h"

using namespace hbeo;

namespace {

struct Frame {
  data::SensorParams p;
  std::vector<float> depth;
  std::vector<uint8_t> mask;
};

// A flat square at depth z with a ragged edge, so the border has both kinds of pixel.
Frame plane(float z) {
  Frame f;
  f.p.width = 97;
  f.p.height = 61;
  const size_t n = size_t(f.p.width) * f.p.height;
  f.depth.assign(n, 0.0f);
  f.mask.assign(n, 0);
  for (int y = 10; y < 50; ++y)
    for (int x = 15 + (y % 3); x < 80 - (y % 5); ++x) {
      f.mask[size_t(y) * f.p.width + x] = 1;
      f.depth[size_t(y) * f.p.width + x] = z;
    }
  return f;
}

bool border(const Frame& f, int x, int y) {
  const int W = f.p.width, H = f.p.height;
  const bool m = f.mask[size_t(y) * W + x] != 0;
  const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
  for (int k = 0; k < 4; ++k) {
    const int u = x + dx[k], v = y + dy[k];
    const bool o = u >= 0 && v >= 0 && u < W && v < H && f.mask[size_t(v) * W + u];
    if (o != m) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("noise is a pure function of the seed", "[sensor]") {
  const Frame f = plane(2.0f);
  const size_t n = f.depth.size();
  std::vector<uint16_t> a(n), b(n), c(n);
  std::vector<uint8_t> ma(n), mb(n), mc(n);
  data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 42, a.data(), ma.data());
  data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 42, b.data(), mb.data());
  data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 43, c.data(), mc.data());
  CHECK(a == b);
  CHECK(ma == mb);
  CHECK(a != c);
  CHECK(ma != mc);
}

TEST_CASE("depth noise has sigma k z^2 and is quantised to millimetres", "[sensor]") {
  for (float z : {1.0f, 2.0f, 3.5f}) {
    const Frame f = plane(z);
    const size_t n = f.depth.size();
    std::vector<uint16_t> mm(n);
    std::vector<uint8_t> m(n);
    double s1 = 0, s2 = 0;
    int cnt = 0;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), seed, mm.data(), m.data());
      for (size_t i = 0; i < n; ++i) {
        if (!m[i]) {
          CHECK(mm[i] == 0);
          continue;
        }
        REQUIRE(mm[i] > 0);
        const double d = double(mm[i]) - 1000.0 * z;
        s1 += d;
        s2 += d * d;
        ++cnt;
      }
    }
    const double sigma = 1.5 * z * z;
    const double mean = s1 / cnt, sd = std::sqrt(s2 / cnt - mean * mean);
    // Rounding adds 1/12 mm^2 of variance.
    const double want = std::sqrt(sigma * sigma + 1.0 / 12.0);
    INFO("z = " << z << " sd = " << sd << " want " << want);
    CHECK(std::fabs(mean) < 5.0 * want / std::sqrt(double(cnt)) + 0.01);
    CHECK(std::fabs(sd / want - 1.0) < 0.03);
  }
}

TEST_CASE("the mask jitter flips border pixels only, about jitter_prob of them", "[sensor]") {
  Frame f = plane(1.0f);
  const size_t n = f.depth.size();
  std::vector<uint16_t> mm(n);
  std::vector<uint8_t> m(n);
  int flips = 0, borders = 0;
  for (uint64_t seed = 100; seed < 140; ++seed) {
    data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), seed, mm.data(), m.data());
    for (int y = 0; y < f.p.height; ++y)
      for (int x = 0; x < f.p.width; ++x) {
        const size_t i = size_t(y) * f.p.width + x;
        const bool b = border(f, x, y);
        borders += b;
        if (m[i] != f.mask[i]) {
          REQUIRE(b);
          ++flips;
          // A dilated pixel takes the object's depth (1 m, sigma 1.5 mm).
          if (m[i]) CHECK(std::abs(int(mm[i]) - 1000) < 12);
        }
      }
  }
  CHECK(std::fabs(double(flips) / borders - 0.5) < 0.03);
  f.p.jitter_prob = 0.0;
  data::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 1, mm.data(), m.data());
  CHECK(m == f.mask);
}

TEST_CASE("pinhole render of a box: silhouette and depth by hand", "[sensor]") {
  data::Mesh box;
  data::add_box(&box, 0, 0, 0, 0.2, 0.1, 0.05);  // half extents (m)
  data::PinholeRenderer ren;
  std::string err;
  REQUIRE(ren.set_mesh(box, &err));
  data::SensorParams p;
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double t[3] = {0.1, -0.05, 2.0};
  std::vector<float> depth(size_t(p.width) * p.height);
  std::vector<uint8_t> mask(depth.size());
  ren.render(p, I, t, depth.data(), mask.data());
  // Front face at z = 1.95 spans x in [-0.1, 0.3], y in [-0.15, 0.05] (camera frame).
  int hits = 0, wrong = 0;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) {
      const double X = (x + 0.5 - p.cx) / p.fx * 1.95, Y = (y + 0.5 - p.cy) / p.fy * 1.95;
      const bool in = X > -0.1 && X < 0.3 && Y > -0.15 && Y < 0.05;
      const bool edge = std::fabs(X + 0.1) < 0.004 || std::fabs(X - 0.3) < 0.004 ||
                        std::fabs(Y + 0.15) < 0.004 || std::fabs(Y - 0.05) < 0.004;
      const size_t i = size_t(y) * p.width + x;
      if (edge) continue;  // a ray that grazes the edge may hit a side face
      if (bool(mask[i]) != in) ++wrong;
      if (in) {
        ++hits;
        CHECK(depth[i] == Approx(1.95f).margin(1e-4));
      }
    }
  CHECK(wrong == 0);
  // About (0.4 * 525 / 1.95) x (0.2 * 525 / 1.95) pixels.
  CHECK(std::abs(hits - int(0.4 * 525 / 1.95 * 0.2 * 525 / 1.95)) < 400);
}

TEST_CASE("placement fills the asked share of the image height", "[sensor]") {
  data::Mesh box;
  data::add_box(&box, 0, 0, 0, 0.5, 0.3, 0.2);
  data::SensorParams p;
  data::SplitMix rng{3};
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  int off = 0;
  for (int i = 0; i < 200; ++i) {
    data::Placement pl;
    REQUIRE(data::place_object(p, box, I, &rng, &pl));
    REQUIRE(pl.fill_target >= p.fill_lo);
    REQUIRE(pl.fill_target <= p.fill_hi);
    // Height 0.6 m at the centre distance (the width 1.0 m may push it back).
    const double fill_centre = p.fy * 0.6 / pl.t[2] / p.height;
    CHECK(fill_centre <= pl.fill_target + 1e-9);
    CHECK(pl.t[2] <= p.max_range_m);
    off += pl.off_centre;
    // The projected box stays inside the image.
    const double near = pl.t[2] - 0.2;
    CHECK(p.fx * (pl.t[0] + 0.5) / near + p.cx < p.width);
    CHECK(p.fx * (pl.t[0] - 0.5) / near + p.cx > 0);
  }
  CHECK(off > 70);
  CHECK(off < 130);
  // A 60 m object cannot fit 30 % of the height within 10 m.
  data::Mesh big;
  data::add_box(&big, 0, 0, 0, 30, 10, 30);
  data::Placement pl;
  CHECK_FALSE(data::place_object(p, big, I, &rng, &pl));
}

// sensor_view + crop_frame_rotation: the object's own voxels rendered through
// the crop's virtual pinhole camera at the crop-frame pose fill the crop's
// silhouette; the pose in the real camera (no ray_R), or turned the wrong
// way, does worse off-centre.
TEST_CASE("sensor_view: the crop-frame pose reproduces the crop", "[sensor]") {
  namespace k = hbeo::kernels;
  data::SplitMix g{3};
  data::Mesh mesh;
  std::string err;
  REQUIRE(data::generate_shape("sofa", &g, &mesh, &err));
  double ext[3];
  REQUIRE(data::normalize_canonical(&mesh, ext, &err));
  const int gsz = 32, C = 64;
  std::vector<uint8_t> occ;
  data::VoxelStats vs;
  REQUIRE(data::voxelize_solid(mesh, gsz, &occ, &vs, &err));
  auto grid = std::make_unique<k::VoxelGrid>();
  REQUIRE(k::voxel_grid_build_u8(occ.data(), gsz, grid.get()) == hbeo::Status::kOk);
  data::SensorParams p;
  p.off_centre_fraction = 1.0;
  data::PinholeRenderer ren;
  REQUIRE(ren.set_mesh(mesh, &err));
  data::SensorBuffers buf;
  buf.resize(p);
  k::AdapterParams ap;
  ap.crop = C;
  std::vector<float> crop(C * C), cd(C * C);
  std::vector<uint8_t> cmask(C * C), sil(C * C);
  auto iou = [&](const std::array<double, 9>& Rd, const k::AdapterInfo& info) {
    float R[9];
    for (int i = 0; i < 9; ++i) R[i] = float(Rd[i]);
    const k::PinholeCrop pc{info.d_min, info.d_mean, info.metric_width};
    k::OrthoFit fit{};
    if (k::raycast_pinhole_fitted(*grid, R, C, ap.margin, pc, cd.data(), sil.data(), &fit) != hbeo::Status::kOk)
      return 0.0;
    int I = 0, U = 0;
    for (int q = 0; q < C * C; ++q) I += sil[q] && cmask[q], U += sil[q] || cmask[q];
    return U ? double(I) / U : 0.0;
  };
  data::SplitMix rng{5};
  double crop_iou = 0, real_iou = 0, wrong_iou = 0;
  int n = 0;
  for (int i = 0; i < 40; ++i) {
    const auto R = data::view_rotation(data::sample_view(&rng));
    data::SensorView sv;
    k::AdapterInfo info;
    if (!data::sensor_view(p, ren, mesh, R.data(), 1.5, &rng, uint64_t(i), &buf, ap, crop.data(), cmask.data(),
                           &info, &sv)) {
      CHECK(sv.reject != nullptr);
      continue;
    }
    CHECK(sv.fill >= p.fill_lo - 0.1);
    CHECK(sv.placement.t[2] <= p.max_range_m);
    crop_iou += iou(data::crop_frame_rotation(info.ray_R, R), info);
    real_iou += iou(R, info);
    // The turn the wrong way round: ray_R R.
    std::array<double, 9> W{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < 3; ++q) W[3 * r + c] += double(info.ray_R[3 * r + q]) * R[3 * q + c];
    wrong_iou += iou(W, info);
    ++n;
  }
  REQUIRE(n >= 30);
  INFO("mean IoU, crop-frame pose " << crop_iou / n << ", real-camera pose " << real_iou / n
                                    << ", turned the wrong way " << wrong_iou / n);
  CHECK(crop_iou / n > 0.85);
  CHECK(crop_iou / n > real_iou / n + 0.01);
  CHECK(crop_iou / n > wrong_iou / n + 0.02);
}

// sensor_view(..., rectify = true): the crop is kernels::rectify_view's of the
// same noisy image, the adapter's info (and so the label's frame) unchanged.
TEST_CASE("sensor_view: rectify gives the rectified crop of the same image", "[sensor]") {
  namespace k = hbeo::kernels;
  data::SplitMix g{4};
  data::Mesh mesh;
  std::string err;
  REQUIRE(data::generate_shape("chair", &g, &mesh, &err));
  double ext[3];
  REQUIRE(data::normalize_canonical(&mesh, ext, &err));
  data::SensorParams p;
  data::PinholeRenderer ren;
  REQUIRE(ren.set_mesh(mesh, &err));
  data::SensorBuffers buf;
  buf.resize(p);
  k::AdapterParams ap;
  const int C = ap.crop;
  std::vector<float> plain(C * C), rect(C * C), ref(C * C);
  std::vector<uint8_t> pm(C * C), rm(C * C), refm(C * C);
  data::SplitMix rng{9};
  int n = 0;
  for (int i = 0; i < 12; ++i) {
    const auto R = data::view_rotation(data::sample_view(&rng));
    data::SplitMix r1 = rng, r2 = rng;
    data::SensorView s1, s2;
    k::AdapterInfo i1, i2;
    const bool ok1 = data::sensor_view(p, ren, mesh, R.data(), 0.8, &r1, uint64_t(i), &buf, ap, plain.data(),
                                       pm.data(), &i1, &s1);
    k::DepthImage img;
    img.width = p.width;
    img.height = p.height;
    img.depth_mm = buf.depth_mm.data();
    img.mask = buf.noisy_mask.data();
    k::RectifyInfo ri;
    const bool okr = ok1 && k::rectify_view(img, data::sensor_camera(p), ap, i1, ref.data(), refm.data(), &ri) ==
                                hbeo::Status::kOk;
    const bool ok2 = data::sensor_view(p, ren, mesh, R.data(), 0.8, &r2, uint64_t(i), &buf, ap, rect.data(),
                                       rm.data(), &i2, &s2, /*rectify=*/true);
    rng = r2;
    REQUIRE(ok2 == okr);
    if (!ok2) continue;
    CHECK(std::memcmp(&i1, &i2, sizeof i1) == 0);
    CHECK(std::memcmp(rect.data(), ref.data(), sizeof(float) * rect.size()) == 0);
    CHECK(std::memcmp(rm.data(), refm.data(), rm.size()) == 0);
    CHECK(std::memcmp(rect.data(), plain.data(), sizeof(float) * rect.size()) != 0);
    ++n;
  }
  REQUIRE(n >= 8);
}
