// Azimuth / elevation / roll extraction inverts the data pipeline's view
// construction (training/data/render.h), over its own view distribution.
#include <catch2/catch.hpp>

#include <cmath>

#include "angles.h"
#include "render.h"

using namespace hbeo;
using hbeo::data::kPi;

namespace {
double wrap_diff(double a, double b) {  // smallest signed difference of two angles
  double d = std::fmod(a - b, 2 * kPi);
  if (d > kPi) d -= 2 * kPi;
  if (d < -kPi) d += 2 * kPi;
  return d;
}
}  // namespace

TEST_CASE("extraction inverts view_rotation over the view distribution", "[angles]") {
  data::SplitMix rng{12345};
  int checked = 0;
  for (int i = 0; i < 5000; ++i) {
    const data::ViewAngles v = data::sample_view(&rng);
    const auto R = data::view_rotation(v);
    const eval::Angles a = eval::view_angles_from_rotation(R.data());
    REQUIRE(a.azimuth >= 0.0);
    REQUIRE(a.azimuth < 2 * kPi);
    CHECK(std::fabs(a.elevation - v.elevation) < 1e-9);
    // Azimuth and roll are undefined at the poles; the distribution reaches
    // them with probability zero, but keep a margin for rounding.
    if (std::fabs(v.elevation) > kPi / 2 - 1e-4) continue;
    CHECK(std::fabs(wrap_diff(a.azimuth, v.azimuth)) < 1e-7);
    CHECK(std::fabs(wrap_diff(a.roll, v.roll)) < 1e-7);
    // Rebuilding R from the extracted angles gives R back.
    const auto R2 = data::view_rotation({a.azimuth, a.elevation, a.roll});
    for (int k = 0; k < 9; ++k) CHECK(std::fabs(R2[k] - R[k]) < 1e-9);
    ++checked;
  }
  CHECK(checked > 4990);
}

TEST_CASE("float poses extract to the same angles within float rounding", "[angles]") {
  data::SplitMix rng{7};
  for (int i = 0; i < 1000; ++i) {
    data::ViewAngles v = data::sample_view(&rng);
    v.elevation = std::max(-1.4, std::min(1.4, v.elevation));  // away from the poles
    const auto R = data::view_rotation(v);
    float Rf[9];
    for (int k = 0; k < 9; ++k) Rf[k] = float(R[k]);
    const eval::Angles a = eval::view_angles_from_rotation(Rf);
    CHECK(std::fabs(wrap_diff(a.azimuth, v.azimuth)) < 1e-5);
    CHECK(std::fabs(a.elevation - v.elevation) < 1e-5);
    CHECK(std::fabs(wrap_diff(a.roll, v.roll)) < 1e-5);
  }
}

TEST_CASE("the front view is azimuth 0, elevation 0; a view from above is elevation > 0",
          "[angles]") {
  const auto F = data::view_rotation({0.0, 0.0, 0.0});
  const eval::Angles f = eval::view_angles_from_rotation(F.data());
  CHECK(std::fabs(f.azimuth) < 1e-12);
  CHECK(std::fabs(f.elevation) < 1e-12);
  CHECK(std::fabs(f.roll) < 1e-12);
  // Object +X (front) faces the camera: it maps to -Z_cam.
  CHECK(F[6] == Approx(-1.0));
  const auto A = data::view_rotation({0.0, 0.5, 0.0});
  // Lifting the camera: the object's up axis tilts away, the top comes into view.
  CHECK(eval::view_angles_from_rotation(A.data()).elevation == Approx(0.5));
  const auto S = data::view_rotation({kPi / 2, 0.0, 0.0});
  CHECK(eval::view_angles_from_rotation(S.data()).azimuth == Approx(kPi / 2));
}
