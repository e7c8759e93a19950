// The procedural generators' versions (procedural.h ProceduralOptions::version):
// version 1 stays the bits every committed dataset was built from; version 2
// spans each class's real range of proportions (docs/data.md).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "procedural.h"

using namespace hbeo::data;

namespace {

uint64_t fnv(uint64_t h, const void* p, size_t n) {
  const auto* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001B3ull;
  return h;
}

// y / x and z / x of the canonical extents of n shapes from seeds 1..n.
void ratios(const char* cls, int version, int n, std::vector<double>* height, std::vector<double>* width) {
  std::string err;
  ProceduralOptions po;
  po.version = version;
  for (int i = 1; i <= n; ++i) {
    SplitMix g{uint64_t(i) * 7919};
    Mesh m;
    REQUIRE(generate_shape(cls, &g, &m, &err, po));
    Aabb b;
    REQUIRE(mesh_bounds(m, &b, &err));
    const double x = b.hi[0] - b.lo[0];
    REQUIRE(x > 0);
    height->push_back((b.hi[1] - b.lo[1]) / x);
    width->push_back((b.hi[2] - b.lo[2]) / x);
  }
  std::sort(height->begin(), height->end());
  std::sort(width->begin(), width->end());
}

}  // namespace

// The hash of the first 20 shapes of every class and version: a change to
// version 1 would silently change the datasets scripts/train-default
// rebuilds, one to version 2 hbeo-v1swx16rg (docs/data.md). The generators
// name each random draw before the call that uses it, so the bits do not
// depend on a compiler's argument order (GCC 12 and clang 14 agree).
TEST_CASE("procedural: each version keeps its shapes, bit for bit", "[procedural]") {
  CHECK(ProceduralOptions{}.version == 1);
  std::string err;
  const uint64_t golden[2] = {0xae2edd8ce0a0191full, 0x531ab6bd9eaa892dull};
  for (int version : {1, 2}) {
    ProceduralOptions po;
    po.version = version;
    uint64_t h = 0xCBF29CE484222325ull;
    for (const char* cls : {"car", "airplane", "sofa", "chair", "table", "bed"})
      for (uint64_t seed = 1; seed <= 20; ++seed) {
        SplitMix g{seed};
        Mesh m;
        REQUIRE(generate_shape(cls, &g, &m, &err, po));
        h = fnv(h, m.v.data(), m.v.size() * sizeof(float));
        h = fnv(h, m.f.data(), m.f.size() * sizeof(uint32_t));
      }
    INFO("version " << version << " hash " << std::hex << h);
    CHECK(h == golden[version - 1]);
  }
}

TEST_CASE("procedural: an unknown generator version is refused", "[procedural]") {
  std::string err;
  for (int v : {0, 3, -1}) {
    ProceduralOptions po;
    po.version = v;
    SplitMix g{1};
    Mesh m;
    CHECK_FALSE(generate_shape("car", &g, &m, &err, po));
    CHECK(err.find("version " + std::to_string(v)) != std::string::npos);
  }
}

TEST_CASE("procedural: version 2 keeps tables and beds, deterministic per seed", "[procedural]") {
  std::string err;
  ProceduralOptions v2;
  v2.version = 2;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    for (const char* cls : {"table", "bed"}) {
      SplitMix a{seed}, b{seed};
      Mesh m1, m2;
      REQUIRE(generate_shape(cls, &a, &m1, &err));
      REQUIRE(generate_shape(cls, &b, &m2, &err, v2));
      CHECK(m1.v == m2.v);
      CHECK(m1.f == m2.f);
    }
    for (const char* cls : {"car", "airplane", "sofa", "chair"}) {
      SplitMix a{seed}, b{seed};
      Mesh m1, m2;
      REQUIRE(generate_shape(cls, &a, &m1, &err, v2));
      REQUIRE(generate_shape(cls, &b, &m2, &err, v2));
      CHECK(m1.v == m2.v);
      CHECK(a.s == b.s);
    }
  }
}

// The ranges docs/data.md gives against the manifest's real training meshes
// (hbeo-data aspects): airplane spans from fighters to gliders, car heights
// around the real cars' instead of version 1's taller ones, chairs from
// stools to tall backs.
TEST_CASE("procedural: version 2 spans the classes' real proportions", "[procedural]") {
  const int n = 400;
  std::vector<double> h1, w1, h2, w2;
  ratios("airplane", 1, n, &h1, &w1);
  ratios("airplane", 2, n, &h2, &w2);
  CHECK(w1.back() < 1.15);  // version 1: span at most about the length
  CHECK(w2.back() > 2.5);   // gliders
  CHECK(w2.front() < 0.6);  // fighters
  CHECK(std::count_if(w2.begin(), w2.end(), [](double w) { return w > 1.5; }) > n / 10);
  h1.clear(), w1.clear(), h2.clear(), w2.clear();
  ratios("car", 1, n, &h1, &w1);
  ratios("car", 2, n, &h2, &w2);
  CHECK(h1[n / 2] > 0.42);  // version 1's median height, above every real training car's 0.31
  CHECK(h2[n / 2] > 0.28);
  CHECK(h2[n / 2] < 0.40);
  CHECK(h2.front() < 0.2);  // sports cars
  CHECK(h2.back() > 0.55);  // vans and city cars
  CHECK(w2[n / 2] < w1[n / 2]);
  h1.clear(), w1.clear(), h2.clear(), w2.clear();
  ratios("chair", 2, n, &h2, &w2);
  CHECK(h2.front() < 0.95);  // stools and armchairs
  CHECK(h2.back() > 2.0);    // tall backs and bar stools
  h2.clear(), w2.clear();
  ratios("sofa", 2, n, &h2, &w2);
  CHECK(w2.front() < 1.0);  // corner sofas: the second leg makes them deep
  CHECK(w2.back() > 2.8);   // long sofas
}
