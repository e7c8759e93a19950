// The sensor track's noise model and pinhole renderer.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "procedural.h"
#include "sensor.h"

using namespace hbeo;

namespace {

struct Frame {
  eval::SensorParams p;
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
  eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 42, a.data(), ma.data());
  eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 42, b.data(), mb.data());
  eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 43, c.data(), mc.data());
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
      eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), seed, mm.data(), m.data());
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
    eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), seed, mm.data(), m.data());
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
  eval::apply_sensor_noise(f.p, f.depth.data(), f.mask.data(), 1, mm.data(), m.data());
  CHECK(m == f.mask);
}

TEST_CASE("pinhole render of a box: silhouette and depth by hand", "[sensor]") {
  data::Mesh box;
  data::add_box(&box, 0, 0, 0, 0.2, 0.1, 0.05);  // half extents (m)
  eval::PinholeRenderer ren;
  std::string err;
  REQUIRE(ren.set_mesh(box, &err));
  eval::SensorParams p;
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
  eval::SensorParams p;
  data::SplitMix rng{3};
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  int off = 0;
  for (int i = 0; i < 200; ++i) {
    eval::Placement pl;
    REQUIRE(eval::place_object(p, box, I, &rng, &pl));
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
  eval::Placement pl;
  CHECK_FALSE(eval::place_object(p, big, I, &rng, &pl));
}
