// Gaussian mixture: log density against double precision, normalisation on a
// grid, extremes, inverse-CDF picking, sample moments, determinism in any
// call order, the logits -> mixture map, and a cross-architecture hash.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/gmm.h"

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

// ln sum_i pi_i N(x | mu_i, diag var_i) in double (paper eq. 3).
double log_density_ref(const hk::Gmm3& g, const double x[3]) {
  std::vector<double> l;
  for (int i = 0; i < g.k; ++i) {
    if (!(g.weight[i] > 0.0f)) continue;
    double q = 0.0, ld = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double dd = x[d] - g.mean[i][d];
      q += dd * dd / g.var[i][d];
      ld += std::log(static_cast<double>(g.var[i][d]));
    }
    l.push_back(std::log(static_cast<double>(g.weight[i])) - 0.5 * q - 0.5 * ld -
                1.5 * std::log(2.0 * M_PI));
  }
  if (l.empty()) return -INFINITY;
  const double m = *std::max_element(l.begin(), l.end());
  if (m == -INFINITY) return -INFINITY;
  double s = 0.0;
  for (double v : l) s += std::exp(v - m);
  return m + std::log(s);
}

hk::Gmm3 random_gmm(std::mt19937& gen, int k, float var_lo_log10, float var_hi_log10) {
  std::uniform_real_distribution<float> mu(-3.0f, 3.0f), lw(-4.0f, 4.0f),
      lv(var_lo_log10, var_hi_log10);
  std::vector<float> logits(k), means(3 * k), vp(3 * k);
  for (int i = 0; i < k; ++i) logits[i] = lw(gen);
  for (float& m : means) m = mu(gen);
  hk::Gmm3 g;
  hk::gmm3_from_logits(k, logits.data(), means.data(), means.data(), 1e-6f, &g);
  for (int i = 0; i < k; ++i)
    for (int d = 0; d < 3; ++d) g.var[i][d] = std::pow(10.0f, lv(gen));
  return g;
}

}  // namespace

TEST_CASE("gmm3_log_density matches a double-precision reference", "[gmm]") {
  std::mt19937 gen(1);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  double e_max = 0.0;
  for (int n = 0; n < 20000; ++n) {
    const int k = 1 + n % hk::kGmmMaxComponents;
    const hk::Gmm3 g = random_gmm(gen, k, -3.0f, 1.0f);
    // Points near a component (typical use) and far away (deep tails).
    const int c = n % k;
    const float scale = (n & 1) ? 1.0f : 30.0f;
    float x[3];
    for (int d = 0; d < 3; ++d) x[d] = g.mean[c][d] + scale * std::sqrt(g.var[c][d]) * nd(gen);
    const double xd[3] = {x[0], x[1], x[2]};
    const double ref = log_density_ref(g, xd);
    const float got = hk::gmm3_log_density(g, x);
    REQUIRE(std::isfinite(got));
    const double e = std::fabs(got - ref) / (1.0 + std::fabs(ref));
    e_max = std::max(e_max, e);
  }
  std::printf("gmm log density max error vs double %.3g (relative to 1+|ref|)\n", e_max);
  REQUIRE(e_max < 2e-6);
}

TEST_CASE("gmm3 density integrates to 1 on a grid", "[gmm]") {
  hk::Gmm3 g;
  g.k = 2;
  g.weight[0] = 0.3f;
  g.weight[1] = 0.7f;
  const float m0[3] = {-0.5f, 0.2f, 0.0f}, m1[3] = {0.6f, -0.3f, 0.4f};
  const float v0[3] = {0.09f, 0.16f, 0.25f}, v1[3] = {0.2f, 0.05f, 0.1f};
  for (int d = 0; d < 3; ++d) {
    g.mean[0][d] = m0[d];
    g.mean[1][d] = m1[d];
    g.var[0][d] = v0[d];
    g.var[1][d] = v1[d];
  }
  const int n = 120;
  const double lo = -3.0, h = 6.0 / n;
  double sum = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l) {
        const float x[3] = {static_cast<float>(lo + (i + 0.5) * h),
                            static_cast<float>(lo + (j + 0.5) * h),
                            static_cast<float>(lo + (l + 0.5) * h)};
        sum += std::exp(static_cast<double>(hk::gmm3_log_density(g, x)));
      }
  sum *= h * h * h;
  std::printf("gmm grid integral %.6f\n", sum);
  REQUIRE(std::fabs(sum - 1.0) < 1e-3);
  // Dropping the -(3/2) ln 2 pi term or a variance log would miss by far more.
}

TEST_CASE("gmm3_log_density: extremes and special cases", "[gmm]") {
  hk::Gmm3 g;
  g.k = 3;
  const float w[3] = {0.5f, 0.25f, 0.25f};
  const float v[3] = {1e-30f, 1.0f, 1e30f};
  for (int i = 0; i < 3; ++i) {
    g.weight[i] = w[i];
    for (int d = 0; d < 3; ++d) {
      g.mean[i][d] = static_cast<float>(i);
      g.var[i][d] = v[i];
    }
  }
  const float far[3] = {1e15f, -1e15f, 1e15f};
  const float at0[3] = {0.0f, 0.0f, 0.0f};
  const float mid[3] = {0.5f, 0.5f, 0.5f};
  for (const float* x : {far, at0, mid}) {
    const float got = hk::gmm3_log_density(g, x);
    const double xd[3] = {x[0], x[1], x[2]};
    const double ref = log_density_ref(g, xd);
    INFO("x0 = " << x[0] << " got " << got << " ref " << ref);
    REQUIRE(std::isfinite(got));
    REQUIRE(std::fabs(got - ref) <= 1e-5 * (1.0 + std::fabs(ref)));
  }
  // All weights zero, or k out of range: -inf.
  hk::Gmm3 z = g;
  for (int i = 0; i < 3; ++i) z.weight[i] = 0.0f;
  CHECK(hk::gmm3_log_density(z, at0) == -INFINITY);
  z = g;
  z.k = 0;
  CHECK(hk::gmm3_log_density(z, at0) == -INFINITY);
  z.k = hk::kGmmMaxComponents + 1;
  CHECK(hk::gmm3_log_density(z, at0) == -INFINITY);
  // A single component far out: exactly its own log density, no underflow to -inf.
  hk::Gmm3 one;
  one.k = 1;
  one.weight[0] = 1.0f;
  for (int d = 0; d < 3; ++d) {
    one.mean[0][d] = 0.0f;
    one.var[0][d] = 1.0f;
  }
  const float x1[3] = {100.0f, 0.0f, 0.0f};
  CHECK(hk::gmm3_log_density(one, x1) == Approx(-5000.0 - 1.5 * std::log(2.0 * M_PI)).epsilon(1e-6));
  const float xn[3] = {NAN, 0.0f, 0.0f};
  CHECK(std::isnan(hk::gmm3_log_density(one, xn)));
}

TEST_CASE("gmm3_pick is the inverse CDF of the weights", "[gmm]") {
  std::mt19937 gen(2);
  std::uniform_real_distribution<float> uw(0.0f, 1.0f);
  for (int n = 0; n < 2000; ++n) {
    hk::Gmm3 g;
    g.k = 1 + n % hk::kGmmMaxComponents;
    for (int i = 0; i < g.k; ++i) g.weight[i] = (n % 5 == 0 && i % 2 == 0) ? 0.0f : uw(gen);
    if (n % 5 == 0) g.weight[g.k - 1] = 0.5f;  // keep one positive weight
    float total = 0.0f;
    for (int i = 0; i < g.k; ++i) total += g.weight[i];
    for (int i = 0; i < g.k; ++i) g.weight[i] /= total;
    for (int t = 0; t < 64; ++t) {
      const float u = t == 0 ? 0.0f : (t == 1 ? 1.0f - 0x1p-24f : uw(gen) * 0.99999994f);
      const int c = hk::gmm3_pick(g, u);
      REQUIRE(c >= 0);
      REQUIRE(c < g.k);
      REQUIRE(g.weight[c] > 0.0f);  // a zero-weight component is never picked
      // Brute force in double: c is where the CDF first exceeds u (up to rounding).
      double lo = 0.0;
      for (int i = 0; i < c; ++i) lo += g.weight[i];
      const double hi = lo + g.weight[c];
      double sum = 0.0;
      for (int i = 0; i < g.k; ++i) sum += g.weight[i];
      REQUIRE(u * sum >= lo - 1e-6);
      REQUIRE(u * sum <= hi + 1e-6);
    }
  }
  // Frequencies over an even grid of u equal the weights.
  hk::Gmm3 g;
  g.k = 5;
  const float w[5] = {0.1f, 0.2f, 0.0f, 0.4f, 0.3f};
  std::copy(w, w + 5, g.weight);
  int count[5] = {0};
  const int kN = 1 << 16;
  for (int j = 0; j < kN; ++j) ++count[hk::gmm3_pick(g, (j + 0.5f) / kN)];
  for (int i = 0; i < 5; ++i) CHECK(std::fabs(count[i] / double(kN) - w[i]) < 1e-4);
  hk::Gmm3 none;
  none.k = 2;
  none.weight[0] = none.weight[1] = 0.0f;
  CHECK(hk::gmm3_pick(none, 0.5f) == 0);
}

TEST_CASE("gmm3_sample: moments match the mixture; pure function of (seed, stream, index)",
          "[gmm]") {
  hk::Gmm3 g;
  g.k = 3;
  const float w[3] = {0.2f, 0.5f, 0.3f};
  const float mu[3][3] = {{1.0f, -2.0f, 0.5f}, {-1.0f, 0.0f, 2.0f}, {0.3f, 1.5f, -1.0f}};
  const float var[3][3] = {{0.1f, 0.5f, 2.0f}, {1.0f, 0.2f, 0.05f}, {0.3f, 0.3f, 0.3f}};
  for (int i = 0; i < 3; ++i) {
    g.weight[i] = w[i];
    for (int d = 0; d < 3; ++d) {
      g.mean[i][d] = mu[i][d];
      g.var[i][d] = var[i][d];
    }
  }
  double em[3] = {0}, ev[3] = {0};
  for (int d = 0; d < 3; ++d) {
    for (int i = 0; i < 3; ++i) em[d] += w[i] * mu[i][d];
    for (int i = 0; i < 3; ++i) ev[d] += w[i] * (var[i][d] + mu[i][d] * mu[i][d]);
    ev[d] -= em[d] * em[d];
  }
  const int kN = 400000;
  double s1[3] = {0}, s2[3] = {0};
  for (int n = 0; n < kN; ++n) {
    float x[3];
    hk::gmm3_sample(g, 77, 4, static_cast<uint64_t>(n), x);
    for (int d = 0; d < 3; ++d) {
      s1[d] += x[d];
      s2[d] += double(x[d]) * x[d];
    }
  }
  for (int d = 0; d < 3; ++d) {
    const double m = s1[d] / kN, v = s2[d] / kN - m * m;
    std::printf("gmm sample axis %d mean %.4f (%.4f) var %.4f (%.4f)\n", d, m, em[d], v, ev[d]);
    CHECK(std::fabs(m - em[d]) < 5.0 * std::sqrt(ev[d] / kN));
    CHECK(std::fabs(v - ev[d]) < 0.02 * ev[d]);  // ~5 standard errors for these mixtures
  }
  // Same triple => same bits, whatever was computed before and in what order.
  std::vector<uint32_t> fwd(3 * 1000), rev(3 * 1000);
  for (int n = 0; n < 1000; ++n) {
    float x[3];
    hk::gmm3_sample(g, 5, 6, static_cast<uint64_t>(n) << 20, x);
    for (int d = 0; d < 3; ++d) fwd[3 * n + d] = bits(x[d]);
  }
  for (int n = 999; n >= 0; --n) {
    float x[3], junk[3];
    hk::gmm3_sample(g, 9, 6, static_cast<uint64_t>(n), junk);  // interleaved other draws
    hk::gmm3_sample(g, 5, 6, static_cast<uint64_t>(n) << 20, x);
    for (int d = 0; d < 3; ++d) rev[3 * n + d] = bits(x[d]);
  }
  REQUIRE(fwd == rev);
  float a[3], b[3], c[3];
  hk::gmm3_sample(g, 5, 6, 1, a);
  hk::gmm3_sample(g, 5, 7, 1, b);
  hk::gmm3_sample(g, 6, 6, 1, c);
  CHECK(std::memcmp(a, b, sizeof a) != 0);
  CHECK(std::memcmp(a, c, sizeof a) != 0);
}

TEST_CASE("gmm3_from_logits: softmax weights and translated-ELU variances", "[gmm]") {
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  for (int n = 0; n < 5000; ++n) {
    const int k = 1 + n % hk::kGmmMaxComponents;
    float logits[hk::kGmmMaxComponents], means[3 * hk::kGmmMaxComponents],
        vp[3 * hk::kGmmMaxComponents];
    for (int i = 0; i < k; ++i) logits[i] = u(gen);
    for (int i = 0; i < 3 * k; ++i) {
      means[i] = u(gen);
      vp[i] = (n % 7 == 0) ? u(gen) * 5.0f : u(gen);
    }
    const float eps = (n % 3 == 0) ? 0.0f : 1e-4f;
    hk::Gmm3 g;
    hk::gmm3_from_logits(k, logits, means, vp, eps, &g);
    REQUIRE(g.k == k);
    double m = logits[0], s = 0.0, wsum = 0.0;
    for (int i = 1; i < k; ++i) m = std::max(m, double(logits[i]));
    for (int i = 0; i < k; ++i) s += std::exp(logits[i] - m);
    for (int i = 0; i < k; ++i) {
      const double ref = std::exp(logits[i] - m) / s;
      // z_i - max rounds to ulp(40)/2 ~ 2e-6 absolute, hence the relative bound.
      REQUIRE(std::fabs(g.weight[i] - ref) <= 5e-6 * ref);
      wsum += g.weight[i];
      for (int d = 0; d < 3; ++d) {
        REQUIRE(bits(g.mean[i][d]) == bits(means[3 * i + d]));
        const float z = vp[3 * i + d];
        const float want = z > 0.0f ? (z + 1.0f) + eps : hk::exp_f32(z) + eps;
        REQUIRE(g.var[i][d] > 0.0f);
        REQUIRE(bits(g.var[i][d]) == bits(std::max(want, 1.17549435e-38f)));
      }
    }
    REQUIRE(std::fabs(wsum - 1.0) < 1e-6);
  }
  // Continuous at z = 0: both branches give 1 + eps.
  const float l1[1] = {0.0f}, m1[3] = {0, 0, 0};
  const float zp[3] = {0x1p-24f, 0.0f, -0x1p-24f};
  hk::Gmm3 g;
  hk::gmm3_from_logits(1, l1, m1, zp, 1e-3f, &g);
  CHECK(std::fabs(g.var[0][0] - g.var[0][1]) <= 1e-6f);
  CHECK(std::fabs(g.var[0][2] - g.var[0][1]) <= 1e-6f);
  CHECK(g.var[0][1] == 1.0f + 1e-3f);
  // Extreme logits and variance pre-activations: finite, normalised, var > 0.
  const float lx[4] = {1e30f, -1e30f, 88.0f, -INFINITY};
  const float mx[12] = {0};
  const float vx[12] = {1e30f, -1e30f, 100.0f, -100.0f, 3e38f, -INFINITY, 0, 0, 0, 0, 0, 0};
  hk::gmm3_from_logits(4, lx, mx, vx, 0.0f, &g);
  double ws = 0.0;
  for (int i = 0; i < 4; ++i) {
    REQUIRE(std::isfinite(g.weight[i]));
    ws += g.weight[i];
    for (int d = 0; d < 3; ++d) {
      REQUIRE(std::isfinite(g.var[i][d]));
      REQUIRE(g.var[i][d] > 0.0f);
    }
  }
  CHECK(ws == Approx(1.0));
  CHECK(g.weight[0] == 1.0f);
  const float origin[3] = {0, 0, 0};
  CHECK(std::isfinite(hk::gmm3_log_density(g, origin)));
  const float lbig[2] = {INFINITY, INFINITY}, lneg[2] = {-INFINITY, -INFINITY};
  hk::gmm3_from_logits(2, lbig, mx, vx, 0.0f, &g);
  CHECK(g.weight[0] == 0.5f);
  CHECK(g.weight[1] == 0.5f);
  hk::gmm3_from_logits(2, lneg, mx, vx, 0.0f, &g);
  CHECK(g.weight[0] == 0.5f);
  hk::gmm3_from_logits(0, lneg, mx, vx, 0.0f, &g);
  CHECK(g.k == 0);
  hk::gmm3_from_logits(hk::kGmmMaxComponents + 1, lneg, mx, vx, 0.0f, &g);
  CHECK(g.k == 0);
  hk::gmm3_from_logits(2, nullptr, mx, vx, 0.0f, &g);
  CHECK(g.k == 0);
}

TEST_CASE("gmm outputs are the same bits on every build", "[gmm][golden]") {
  uint64_t h = 0xcbf29ce484222325ull;
  uint32_t state = 99u;
  auto next = [&state]() {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) * 0x1p-24f;
  };
  for (int n = 0; n < 2000; ++n) {
    const int k = 1 + n % 5;
    float logits[5], means[15], vp[15];
    for (int i = 0; i < k; ++i) logits[i] = next() * 10.0f - 5.0f;
    for (int i = 0; i < 3 * k; ++i) {
      means[i] = next() * 6.0f - 3.0f;
      vp[i] = next() * 8.0f - 6.0f;
    }
    hk::Gmm3 g;
    hk::gmm3_from_logits(k, logits, means, vp, 1e-4f, &g);
    for (int i = 0; i < k; ++i) {
      h = fnv1a(h, bits(g.weight[i]));
      for (int d = 0; d < 3; ++d) h = fnv1a(h, bits(g.var[i][d]));
    }
    float x[3];
    hk::gmm3_sample(g, 1234, 5, static_cast<uint64_t>(n), x);
    for (float v : x) h = fnv1a(h, bits(v));
    h = fnv1a(h, bits(hk::gmm3_log_density(g, x)));
    h = fnv1a(h, static_cast<uint32_t>(hk::gmm3_pick(g, next())));
  }
  std::printf("gmm golden hash 0x%016llx\n", static_cast<unsigned long long>(h));
  CHECK(h == 0xc1a77affa10c5fdaull);
}
