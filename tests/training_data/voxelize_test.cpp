// Solid voxelizer (training/data/voxelize.h): exact against brute force on
// random axis-aligned boxes, analytic volumes of closed meshes within the
// Steiner bound, and solid results for meshes with cracks and holes.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "dataset.h"
#include "procedural.h"
#include "voxelize.h"

using namespace hbeo::data;

namespace {

size_t count(const std::vector<uint8_t>& occ) {
  size_t n = 0;
  for (uint8_t b : occ) n += b;
  return n;
}

// The solid covered by the conservative voxelization lies between the shape
// and the shape grown by the voxel diagonal r = sqrt(3) h. Steiner's formula
// for a convex body: V(K + rB) = V + A r + M r^2 + 4/3 pi r^3, with M the
// integrated mean curvature (pi * sum of edge length * exterior angle / ... ).
double steiner_bound_sphere(double R, double r) { return 4.0 / 3.0 * kPi * std::pow(R + r, 3); }
double steiner_bound_box(double a, double b, double c, double r) {
  return a * b * c + 2 * (a * b + b * c + a * c) * r + kPi * (a + b + c) * r * r + 4.0 / 3.0 * kPi * r * r * r;
}

}  // namespace

TEST_CASE("voxelize: random axis-aligned boxes match brute force exactly", "[voxelize]") {
  std::mt19937 rng(1);
  // Inside the canonical cube, as normalised meshes are (parts crossing the
  // cube's faces would let the outside fill in through the cut).
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int trial = 0; trial < 1000; ++trial) {
    const int g = 3 + int(rng() % 31);  // odd and even sizes
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      double a = u(rng), b = u(rng);
      if (a > b) std::swap(a, b);
      if (b - a < 1e-3) a = b - 1e-3;  // thin slabs allowed, degenerate not
      lo[k] = a;
      hi[k] = b;
    }
    Mesh m;
    add_box(&m, (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2, (hi[0] - lo[0]) / 2,
            (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2);
    // The mesh stores floats: brute force on the stored corners.
    for (int k = 0; k < 3; ++k) {
      lo[k] = m.v[k];
      hi[k] = m.v[21 + k];
    }
    std::vector<uint8_t> occ;
    std::string err;
    VoxelStats st;
    REQUIRE(voxelize_solid(m, g, &occ, &st, &err));
    size_t mismatches = 0;
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x) {
          const int idx[3] = {x, y, z};
          bool in = true;
          for (int k = 0; k < 3; ++k) {
            // Closed voxel against closed box, with the voxelizer's own voxel bounds.
            const double c = (idx[k] + 0.5) * (1.0 / g) - 0.5, h = 0.5 / g;
            in = in && (c - h <= hi[k]) && (c + h >= lo[k]);
          }
          mismatches += (occ[(size_t(z) * g + y) * g + x] != 0) != in;
        }
    INFO("trial " << trial << " g " << g);
    REQUIRE(mismatches == 0);
  }
}

TEST_CASE("voxelize: sphere and cube volumes lie within the analytic bounds", "[voxelize]") {
  for (int g : {16, 32, 48, 64}) {
    const double h = 1.0 / g, r = std::sqrt(3.0) * h;
    // Sphere, finely tessellated; the polyhedron is inside the sphere, whose
    // inscribed radius is R cos(pi / n) or better.
    const double R = 0.41;
    Mesh s;
    add_ellipsoid(&s, 0.013, -0.021, 0.007, R, R, R, 96, 48);
    std::vector<uint8_t> occ;
    std::string err;
    REQUIRE(voxelize_solid(s, g, &occ, nullptr, &err));
    const double vol = count(occ) * h * h * h;
    const double Rin = R * std::cos(kPi / 48);
    INFO("g " << g << " sphere volume " << vol << " analytic " << 4.0 / 3.0 * kPi * R * R * R);
    CHECK(vol >= 4.0 / 3.0 * kPi * Rin * Rin * Rin);
    CHECK(vol <= steiner_bound_sphere(R, r));
    // Relative error shrinks with the grid: within 3 * A * h / V.
    CHECK(std::fabs(vol / (4.0 / 3.0 * kPi * R * R * R) - 1) < 3 * 3 * h / R);

    Mesh c;
    const double a = 0.61, b = 0.37, d = 0.29;
    add_box(&c, 0.031, 0.017, -0.043, a / 2, b / 2, d / 2);
    REQUIRE(voxelize_solid(c, g, &occ, nullptr, &err));
    const double cv = count(occ) * h * h * h;
    INFO("g " << g << " box volume " << cv << " analytic " << a * b * d);
    CHECK(cv >= a * b * d);
    CHECK(cv <= steiner_bound_box(a, b, d, r));
  }
}

TEST_CASE("voxelize: cracked and holed meshes still come out solid", "[voxelize]") {
  const int g = 32;
  std::string err;
  std::vector<uint8_t> closed, cracked, holed;
  // Reference: the closed sphere.
  Mesh s;
  add_ellipsoid(&s, 0, 0, 0, 0.4, 0.4, 0.4, 64, 32);
  REQUIRE(voxelize_solid(s, g, &closed, nullptr, &err));
  // Holes: drop every 7th triangle (each far smaller than a voxel).
  Mesh h = s;
  h.f.clear();
  for (size_t t = 0; t < s.num_triangles(); ++t)
    if (t % 7 != 3)
      for (int k = 0; k < 3; ++k) h.f.push_back(s.f[3 * t + k]);
  REQUIRE(voxelize_solid(h, g, &holed, nullptr, &err));
  // Cracks: every triangle gets its own vertices, shrunk towards its centroid
  // by a fraction of a voxel (no shared edges at all: a triangle soup).
  Mesh c;
  for (size_t t = 0; t < s.num_triangles(); ++t) {
    float ctr[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) ctr[a] += s.v[3 * s.f[3 * t + k] + a] / 3;
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a) {
        const float p = s.v[3 * s.f[3 * t + k] + a];
        c.v.push_back(ctr[a] + (p - ctr[a]) * 0.9f);
      }
      c.f.push_back(uint32_t(c.num_vertices() - 1));
    }
  }
  REQUIRE(voxelize_solid(c, g, &cracked, nullptr, &err));
  const size_t n = count(closed);
  // The interior is filled: the centre voxel and the mass are there.
  const size_t centre = (size_t(g / 2) * g + g / 2) * g + g / 2;
  CHECK(holed[centre] == 1);
  CHECK(cracked[centre] == 1);
  CHECK(count(holed) >= n * 99 / 100);
  CHECK(count(cracked) >= n * 99 / 100);
  CHECK(count(holed) <= n);
  CHECK(count(cracked) <= n);
  // Overlapping parts: the union of two boxes is one solid.
  Mesh u;
  add_box(&u, -0.1, 0, 0, 0.3, 0.1, 0.1);
  add_box(&u, 0.1, 0, 0, 0.1, 0.3, 0.1);
  std::vector<uint8_t> uo;
  REQUIRE(voxelize_solid(u, g, &uo, nullptr, &err));
  CHECK(uo[centre] == 1);
  // An open box (one face missing, larger than a voxel) is a shell, not a solid:
  // the fill enters through the hole. This is the documented limit.
  Mesh open;
  add_box(&open, 0, 0, 0, 0.3, 0.3, 0.3);
  open.f.resize(open.f.size() - 6);
  std::vector<uint8_t> oo;
  REQUIRE(voxelize_solid(open, g, &oo, nullptr, &err));
  CHECK(oo[centre] == 0);
}

TEST_CASE("voxelize: bad input gives errors, never a crash", "[voxelize]") {
  std::vector<uint8_t> occ;
  std::string err;
  Mesh empty;
  CHECK_FALSE(voxelize_solid(empty, 32, &occ, nullptr, &err));
  CHECK(err.find("empty") != std::string::npos);
  Mesh m;
  add_box(&m, 0, 0, 0, 0.2, 0.2, 0.2);
  CHECK_FALSE(voxelize_solid(m, 1, &occ, nullptr, &err));
  CHECK_FALSE(voxelize_solid(m, 1000, &occ, nullptr, &err));
  Mesh bad = m;
  bad.f[5] = 1000;
  CHECK_FALSE(voxelize_solid(bad, 32, &occ, nullptr, &err));
  CHECK(err.find("index") != std::string::npos);
  Mesh nan = m;
  nan.v[4] = NAN;
  CHECK_FALSE(voxelize_solid(nan, 32, &occ, nullptr, &err));
  CHECK(err.find("non-finite") != std::string::npos);
  Mesh far;
  add_box(&far, 5, 5, 5, 0.1, 0.1, 0.1);
  CHECK_FALSE(voxelize_solid(far, 32, &occ, nullptr, &err));
}

TEST_CASE("voxelize: pack_voxels follows the dataset bit layout", "[voxelize]") {
  std::mt19937 rng(2);
  for (int t = 0; t < 1000; ++t) {
    const int g = 4 * (1 + int(rng() % 4));
    std::vector<uint8_t> occ(size_t(g) * g * g);
    for (auto& b : occ) b = uint8_t(rng() & 1);
    Object o;
    o.voxels = pack_voxels(occ);
    REQUIRE(o.voxels.size() == occ.size() / 8);
    for (int i = 0; i < 20; ++i) {
      const int x = int(rng() % g), y = int(rng() % g), z = int(rng() % g);
      REQUIRE(o.voxel(g, x, y, z) == (occ[(size_t(z) * g + y) * g + x] != 0));
    }
  }
}
