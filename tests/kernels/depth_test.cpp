// Depth agreement kernels (kernels/depth.h) against plain references over
// many random inputs: the radix select against a full sort at every rank,
// the masked differences and the nearest hit against direct loops.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/depth.h"

using namespace hbeo::kernels;

namespace {

uint32_t bits(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// The order nth_smallest_f32 promises: numeric, and -0 below +0.
bool before(float a, float b) {
  if (a != b) return a < b;
  return std::signbit(a) && !std::signbit(b);
}

// Values that stress a radix select: many equal keys, keys that share
// their top bytes, both signs, zeros of both signs, infinities, denormals.
std::vector<float> random_values(std::mt19937& rng, int n, int kind) {
  std::vector<float> v(static_cast<size_t>(n));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < n; ++i) {
    switch (kind) {
      case 0: v[size_t(i)] = u(rng); break;
      case 1: v[size_t(i)] = float(int(rng() % 7) - 3); break;  // few distinct values
      case 2: v[size_t(i)] = 0.05f + 1e-6f * float(rng() % 64); break;  // shared top bytes
      case 3: {
        const float pick[] = {0.0f, -0.0f, INFINITY, -INFINITY, 1e-40f, -1e-40f, 3.0f, -3.0f};
        v[size_t(i)] = pick[rng() % 8];
        break;
      }
      default: v[size_t(i)] = u(rng) * std::ldexp(1.0f, int(rng() % 60) - 30); break;
    }
  }
  return v;
}

}  // namespace

TEST_CASE("nth_smallest_f32 is the sorted value at every rank, bit for bit", "[depth]") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = trial < 40 ? trial + 1 : 1 + int(rng() % 5000);
    const int kind = trial % 5;
    const std::vector<float> v = random_values(rng, n, kind);
    std::vector<float> sorted = v;
    std::sort(sorted.begin(), sorted.end(), before);
    const int ranks[] = {0, n / 2, n - 1, int(rng() % uint32_t(n))};
    for (int k : ranks) {
      std::vector<float> w = v;
      const float got = nth_smallest_f32(w.data(), n, k);
      INFO("n " << n << " kind " << kind << " k " << k);
      CHECK(bits(got) == bits(sorted[size_t(k)]));
    }
  }
  // Every rank of one small array with duplicates and both zeros.
  const std::vector<float> v = {2.0f, -0.0f, 0.0f, 2.0f, -1.0f, 0.0f, INFINITY, -0.0f, -1.0f};
  std::vector<float> sorted = v;
  std::sort(sorted.begin(), sorted.end(), before);
  for (int k = 0; k < int(v.size()); ++k) {
    std::vector<float> w = v;
    CHECK(bits(nth_smallest_f32(w.data(), int(w.size()), k)) == bits(sorted[size_t(k)]));
  }
}

TEST_CASE("depth_differences and render_near_depth match direct loops", "[depth]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 3.0f);
  for (int trial = 0; trial < 200; ++trial) {
    const int px = 1 + int(rng() % 4096);
    std::vector<uint8_t> sil(static_cast<size_t>(px)), mask(static_cast<size_t>(px));
    std::vector<float> depth(static_cast<size_t>(px)), crop(static_cast<size_t>(px));
    const uint32_t density = rng() % 5;  // from empty to full silhouettes
    for (int p = 0; p < px; ++p) {
      sil[size_t(p)] = uint8_t(rng() % 4 < density ? 1 + rng() % 255 : 0);
      mask[size_t(p)] = uint8_t(rng() % 3 != 0 ? 1 : 0);
      depth[size_t(p)] = u(rng);
      crop[size_t(p)] = u(rng);
    }
    float zmin = INFINITY;
    for (int p = 0; p < px; ++p)
      if (sil[size_t(p)] != 0 && depth[size_t(p)] < zmin) zmin = depth[size_t(p)];
    CHECK(bits(render_near_depth(sil.data(), depth.data(), px)) == bits(zmin));
    const float side = 0.5f + u(rng);
    std::vector<float> want;
    for (int p = 0; p < px; ++p)
      if (sil[size_t(p)] != 0 && mask[size_t(p)] != 0)
        want.push_back(crop[size_t(p)] - (depth[size_t(p)] - zmin) / side);
    std::vector<float> got(static_cast<size_t>(px), -7.0f);
    const int n = depth_differences(crop.data(), mask.data(), sil.data(), depth.data(), px, zmin,
                                    side, got.data());
    REQUIRE(n == int(want.size()));
    if (n > 0) CHECK(std::memcmp(got.data(), want.data(), sizeof(float) * size_t(n)) == 0);
  }
}
