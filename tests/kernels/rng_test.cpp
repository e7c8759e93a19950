// Philox4x32-10 against the Random123 known-answer vectors and an independent
// re-implementation; statistics of uniforms, normals and uniform rotations;
// a golden hash that must match on x86-64 and aarch64.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/rng.h"

namespace hk = hbeo::kernels;

namespace {

uint32_t bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

uint64_t fnv1a(uint64_t h, uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    h ^= (v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

// Written from the paper's description with the key schedule unrolled:
// round i uses key + i * (W0, W1).
hk::Philox4 philox_reference(const uint32_t ctr[4], const uint32_t key[2]) {
  uint64_t c[4] = {ctr[0], ctr[1], ctr[2], ctr[3]};
  for (uint64_t i = 0; i < 10; ++i) {
    const uint64_t k0 = (key[0] + i * 0x9E3779B9ull) & 0xffffffffull;
    const uint64_t k1 = (key[1] + i * 0xBB67AE85ull) & 0xffffffffull;
    const uint64_t p0 = 0xD2511F53ull * c[0];
    const uint64_t p1 = 0xCD9E8D57ull * c[2];
    const uint64_t n[4] = {(p1 >> 32) ^ c[1] ^ k0, p1 & 0xffffffffull, (p0 >> 32) ^ c[3] ^ k1,
                           p0 & 0xffffffffull};
    std::copy(n, n + 4, c);
  }
  return hk::Philox4{{static_cast<uint32_t>(c[0]), static_cast<uint32_t>(c[1]),
                      static_cast<uint32_t>(c[2]), static_cast<uint32_t>(c[3])}};
}

}  // namespace

TEST_CASE("Philox4x32-10 matches the Random123 known-answer vectors", "[rng]") {
  struct Kat {
    uint32_t ctr[4], key[2], out[4];
  };
  // Random123 kat_vectors: "philox4x32 10 <ctr> <key> <expected>".
  const Kat kats[3] = {
      {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}},
      {{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
       {0xffffffffu, 0xffffffffu},
       {0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}},
      {{0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u},
       {0xa4093822u, 0x299f31d0u},
       {0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}},
  };
  for (const Kat& k : kats) {
    const hk::Philox4 r =
        hk::philox4x32_10(k.ctr[0], k.ctr[1], k.ctr[2], k.ctr[3], k.key[0], k.key[1]);
    for (int i = 0; i < 4; ++i) CHECK(r.v[i] == k.out[i]);
  }
}

TEST_CASE("Philox4x32-10 equals an independent implementation", "[rng]") {
  std::mt19937 gen(1);
  for (int n = 0; n < 10000; ++n) {
    uint32_t ctr[4], key[2];
    for (uint32_t& c : ctr) c = static_cast<uint32_t>(gen());
    for (uint32_t& k : key) k = static_cast<uint32_t>(gen());
    const hk::Philox4 a = hk::philox4x32_10(ctr[0], ctr[1], ctr[2], ctr[3], key[0], key[1]);
    const hk::Philox4 b = philox_reference(ctr, key);
    for (int i = 0; i < 4; ++i) REQUIRE(a.v[i] == b.v[i]);
  }
}

TEST_CASE("rng_bits is the documented pure function of (seed, stream, index)", "[rng]") {
  std::mt19937_64 gen(2);
  for (int n = 0; n < 10000; ++n) {
    const uint64_t seed = gen(), index = gen();
    const uint32_t stream = static_cast<uint32_t>(gen());
    const hk::Philox4 a = hk::rng_bits(seed, stream, index);
    const hk::Philox4 b = hk::philox4x32_10(
        static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32), stream, 0u,
        static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32));
    for (int i = 0; i < 4; ++i) REQUIRE(a.v[i] == b.v[i]);
    // Each of seed high word, stream and index high word changes the output.
    const hk::Philox4 c = hk::rng_bits(seed ^ (1ull << 40), stream, index);
    const hk::Philox4 d = hk::rng_bits(seed, stream ^ 1u, index);
    const hk::Philox4 e = hk::rng_bits(seed, stream, index ^ (1ull << 33));
    REQUIRE(std::memcmp(&a, &c, sizeof a) != 0);
    REQUIRE(std::memcmp(&a, &d, sizeof a) != 0);
    REQUIRE(std::memcmp(&a, &e, sizeof a) != 0);
  }
}

TEST_CASE("rng_uniform01 is exact k 2^-24 in [0, 1) with the right moments", "[rng]") {
  CHECK(hk::rng_uniform01(0u) == 0.0f);
  CHECK(hk::rng_uniform01(0xffffffffu) == 1.0f - 0x1p-24f);
  CHECK(hk::rng_uniform01(0x80000000u) == 0.5f);
  std::mt19937 gen(3);
  for (int n = 0; n < 100000; ++n) {
    const uint32_t w = static_cast<uint32_t>(gen());
    REQUIRE(hk::rng_uniform01(w) == static_cast<float>(static_cast<double>(w >> 8) * 0x1p-24));
  }
  const int kN = 1 << 20;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < kN / 4; ++i) {
    const hk::Philox4 b = hk::rng_bits(7, 1, static_cast<uint64_t>(i));
    for (uint32_t w : b.v) {
      const double u = hk::rng_uniform01(w);
      REQUIRE(u >= 0.0);
      REQUIRE(u < 1.0);
      sum += u;
      sum2 += u * u;
    }
  }
  const double mean = sum / kN, var = sum2 / kN - mean * mean;
  std::printf("rng uniform mean %.6f var %.6f (1/12 = %.6f)\n", mean, var, 1.0 / 12.0);
  // 5 standard errors: sd(mean) = 0.289/sqrt(N), sd(var) = 0.0745/sqrt(N).
  CHECK(std::fabs(mean - 0.5) < 5.0 * 0.2887 / std::sqrt(kN));
  CHECK(std::fabs(var - 1.0 / 12.0) < 5.0 * 0.0745 / std::sqrt(kN));
}

TEST_CASE("rng_normal2 gives standard normals", "[rng]") {
  const int kN = 1 << 19;  // pairs
  double s1 = 0.0, s2 = 0.0, s4 = 0.0, cross = 0.0, inside1 = 0.0, maxabs = 0.0;
  for (int i = 0; i < kN; ++i) {
    float z[2];
    hk::rng_normal2(11, 3, static_cast<uint64_t>(i), z);
    for (float v : z) {
      REQUIRE(std::isfinite(v));
      s1 += v;
      s2 += static_cast<double>(v) * v;
      s4 += static_cast<double>(v) * v * v * v;
      inside1 += std::fabs(v) < 1.0f ? 1.0 : 0.0;
      maxabs = std::max(maxabs, static_cast<double>(std::fabs(v)));
    }
    cross += static_cast<double>(z[0]) * z[1];
  }
  const double n = 2.0 * kN;
  const double mean = s1 / n, var = s2 / n - mean * mean, kurt = s4 / n;
  std::printf("rng normal mean %.5f var %.5f E[z^4] %.4f P(|z|<1) %.5f max|z| %.3f\n", mean,
              var, kurt, inside1 / n, maxabs);
  CHECK(std::fabs(mean) < 5.0 / std::sqrt(n));
  CHECK(std::fabs(var - 1.0) < 5.0 * std::sqrt(2.0 / n));
  CHECK(std::fabs(kurt - 3.0) < 5.0 * std::sqrt(96.0 / n));
  CHECK(std::fabs(inside1 / n - 0.682689492) < 5.0 * 0.4654 / std::sqrt(n));
  CHECK(std::fabs(cross / kN) < 5.0 / std::sqrt(static_cast<double>(kN)));  // pair uncorrelated
  CHECK(maxabs <= 5.7707);  // the bound that u1 in (0, 1] promises
  // Pure function: recomputing any index, in any order, gives the same bits.
  for (int i = 999; i >= 0; --i) {
    float a[2], b[2];
    hk::rng_normal2(11, 3, static_cast<uint64_t>(i) * 7919u, a);
    hk::rng_normal2(11, 3, static_cast<uint64_t>(i) * 7919u, b);
    REQUIRE(bits(a[0]) == bits(b[0]));
    REQUIRE(bits(a[1]) == bits(b[1]));
  }
}

TEST_CASE("rng_uniform_quat is Haar-uniform on SO(3)", "[rng]") {
  const int kN = 200000;
  std::vector<double> angles;
  angles.reserve(kN);
  double meanR[9] = {0};
  for (int i = 0; i < kN; ++i) {
    float q[4];
    hk::rng_uniform_quat(5, 2, static_cast<uint64_t>(i), q);
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double norm = std::sqrt(w * w + x * x + y * y + z * z);
    REQUIRE(std::fabs(norm - 1.0) < 4e-7);
    REQUIRE(q[0] >= 0.0f);
    angles.push_back(2.0 * std::acos(std::min(1.0, w / norm)));
    const double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                         2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                         2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
    for (int k = 0; k < 9; ++k) meanR[k] += R[k] / kN;
  }
  // Kolmogorov-Smirnov against the Haar angle law F(t) = (t - sin t) / pi,
  // density (1 - cos t) / pi on [0, pi].
  std::sort(angles.begin(), angles.end());
  double d = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double f = (angles[i] - std::sin(angles[i])) / M_PI;
    d = std::max(d, std::max(f - static_cast<double>(i) / kN, static_cast<double>(i + 1) / kN - f));
  }
  std::printf("rng quat KS D = %.5f (1%% critical %.5f)\n", d, 1.628 / std::sqrt(kN));
  CHECK(d < 1.628 / std::sqrt(kN));
  // Each entry of a Haar rotation has mean 0 and variance 1/3.
  for (int k = 0; k < 9; ++k) CHECK(std::fabs(meanR[k]) < 5.0 * std::sqrt(1.0 / 3.0 / kN));
  // A biased generator (angle uniform on [0, pi]) must fail the same KS test.
  double dbad = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double t = M_PI * (i + 0.5) / kN;
    const double f = (t - std::sin(t)) / M_PI;
    dbad = std::max(dbad, std::fabs(f - (i + 0.5) / kN));
  }
  CHECK(dbad > 1.628 / std::sqrt(kN));
}

TEST_CASE("rng outputs are the same bits on every build", "[rng][golden]") {
  uint64_t h = 0xcbf29ce484222325ull;
  for (uint64_t i = 0; i < 20000; ++i) {
    const hk::Philox4 b = hk::rng_bits(0x123456789abcdefull, 9, i * 3);
    for (uint32_t w : b.v) h = fnv1a(h, w);
    float z[2], q[4];
    hk::rng_normal2(42, 1, i, z);
    hk::rng_uniform_quat(42, 2, i, q);
    h = fnv1a(h, bits(z[0]));
    h = fnv1a(h, bits(z[1]));
    for (float v : q) h = fnv1a(h, bits(v));
  }
  std::printf("rng golden hash 0x%016llx\n", static_cast<unsigned long long>(h));
  CHECK(h == 0x2e39c55b5ab99a2cull);
}
