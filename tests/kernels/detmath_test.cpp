// detmath against glibc in double: max ULP error over >= 10^6 inputs per
// function, the special values of the header, and a bit-exact hash of many
// outputs that must be the same on x86-64 and aarch64 (checked under qemu).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "hbeo/kernels/detmath.h"

namespace hk = hbeo::kernels;

namespace {

constexpr int kCases = 1 << 20;  // >= 10^6 inputs per function

uint32_t bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
float from_bits(uint32_t u) {
  float x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

// Error of got in units of the float ulp at the exact value ref.
double ulp_error(float got, double ref) {
  const double a = std::fabs(ref);
  double ulp;
  if (a < 0x1p-126) {
    ulp = 0x1p-149;
  } else {
    int e;
    std::frexp(a, &e);  // a = m 2^e, m in [0.5, 1)
    ulp = std::ldexp(1.0, e - 24);
  }
  return std::fabs(static_cast<double>(got) - ref) / ulp;
}

struct Worst {
  double ulp = 0.0;
  float at = 0.0f;
  void add(double u, float x) {
    if (u > ulp) {
      ulp = u;
      at = x;
    }
  }
};

template <class F, class R>
Worst sweep_uniform(F f, R ref, float lo, float hi, uint32_t seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  Worst w;
  for (int i = 0; i < kCases; ++i) {
    const float x = d(gen);
    w.add(ulp_error(f(x), ref(static_cast<double>(x))), x);
  }
  return w;
}

// Random bit patterns inside [lo_bits, hi_bits]: covers every binade evenly.
template <class F, class R>
Worst sweep_bits(F f, R ref, uint32_t lo_bits, uint32_t hi_bits, bool negate, uint32_t seed) {
  std::mt19937 gen(seed);
  std::uniform_int_distribution<uint32_t> d(lo_bits, hi_bits);
  Worst w;
  for (int i = 0; i < kCases; ++i) {
    float x = from_bits(d(gen));
    if (negate && (i & 1)) x = -x;
    w.add(ulp_error(f(x), ref(static_cast<double>(x))), x);
  }
  return w;
}

void report(const char* name, const Worst& w) {
  std::printf("detmath %-10s max %.3f ulp at %.9g\n", name, w.ulp, static_cast<double>(w.at));
}

uint64_t fnv1a(uint64_t h, uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    h ^= (v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

TEST_CASE("exp_f32 accuracy and special values", "[detmath]") {
  auto f = [](float x) { return hk::exp_f32(x); };
  auto r = [](double x) { return std::exp(x); };
  // Normal results only (below -87.33 the result is subnormal; see below).
  Worst w = sweep_uniform(f, r, -87.33f, 88.72f, 1);
  Worst w2 = sweep_uniform(f, r, -1.0f, 1.0f, 2);
  Worst w3 = sweep_bits(f, r, 0u, 0x39000000u, true, 3);  // |x| < 2^-13
  report("exp", w);
  report("exp[-1,1]", w2);
  REQUIRE(w.ulp <= 1.0);
  REQUIRE(w2.ulp <= 1.0);
  REQUIRE(w3.ulp <= 1.0);
  // Subnormal results: at most one subnormal ulp (2^-149) off.
  Worst ws = sweep_uniform(f, r, -103.9f, -87.34f, 4);
  report("exp(sub)", ws);
  REQUIRE(ws.ulp <= 1.0);
  CHECK(std::isnan(hk::exp_f32(std::numeric_limits<float>::quiet_NaN())));
  CHECK(std::isnan(hk::exp_f32(-std::numeric_limits<float>::quiet_NaN())));
  CHECK(hk::exp_f32(INFINITY) == INFINITY);
  CHECK(hk::exp_f32(-INFINITY) == 0.0f);
  CHECK(hk::exp_f32(0.0f) == 1.0f);
  CHECK(hk::exp_f32(-0.0f) == 1.0f);
  CHECK(hk::exp_f32(88.7229f) == INFINITY);
  CHECK(hk::exp_f32(88.72283f) < INFINITY);
  CHECK(hk::exp_f32(88.72283f) > 3.4e38f);
  CHECK(hk::exp_f32(-104.0f) == 0.0f);
  CHECK(hk::exp_f32(-103.0f) > 0.0f);
  CHECK(hk::exp_f32(1.0f) == 2.71828183f);
}

TEST_CASE("log_f32 accuracy and special values", "[detmath]") {
  auto f = [](float x) { return hk::log_f32(x); };
  auto r = [](double x) { return std::log(x); };
  Worst w = sweep_bits(f, r, 1u, 0x7f7fffffu, false, 5);  // every positive finite, denormals too
  Worst w2 = sweep_uniform(f, r, 0.5f, 2.0f, 6);
  report("log", w);
  report("log[.5,2]", w2);
  REQUIRE(w.ulp <= 1.0);
  REQUIRE(w2.ulp <= 1.0);
  CHECK(hk::log_f32(0.0f) == -INFINITY);
  CHECK(hk::log_f32(-0.0f) == -INFINITY);
  CHECK(std::isnan(hk::log_f32(-1.0f)));
  CHECK(std::isnan(hk::log_f32(-INFINITY)));
  CHECK(std::isnan(hk::log_f32(std::numeric_limits<float>::quiet_NaN())));
  CHECK(hk::log_f32(INFINITY) == INFINITY);
  CHECK(hk::log_f32(1.0f) == 0.0f);
  CHECK(hk::log_f32(0x1p-149f) == Approx(-103.278929903).epsilon(1e-7));
}

TEST_CASE("log1p_f32 accuracy and special values", "[detmath]") {
  auto f = [](float x) { return hk::log1p_f32(x); };
  auto r = [](double x) { return std::log1p(x); };
  Worst w = sweep_bits(f, r, 0u, 0x7f7fffffu, false, 7);            // x >= 0
  Worst w2 = sweep_bits(f, r, 0x80000000u, 0xbf7fffffu, false, 8);  // -1 < x <= -0
  Worst w3 = sweep_uniform(f, r, -0.5f, 1.0f, 9);
  report("log1p", w);
  report("log1p(<0)", w2);
  report("log1p[-.5,1]", w3);
  REQUIRE(w.ulp <= 1.0);
  REQUIRE(w2.ulp <= 1.0);
  REQUIRE(w3.ulp <= 1.0);
  CHECK(hk::log1p_f32(-1.0f) == -INFINITY);
  CHECK(std::isnan(hk::log1p_f32(-1.5f)));
  CHECK(std::isnan(hk::log1p_f32(std::numeric_limits<float>::quiet_NaN())));
  CHECK(hk::log1p_f32(INFINITY) == INFINITY);
  CHECK(bits(hk::log1p_f32(-0.0f)) == bits(-0.0f));
  CHECK(hk::log1p_f32(1e-30f) == 1e-30f);
  CHECK(hk::log1p_f32(0x1p-140f) == 0x1p-140f);  // denormal passes through
}

TEST_CASE("sin/cos/sincos accuracy and special values", "[detmath]") {
  constexpr float k8pi = 25.1327412f;
  // Near the zeros of sin/cos the relative error of any float reduction is
  // unbounded; there the contract is absolute error <= 2^-24.
  std::mt19937 gen(10);
  std::uniform_real_distribution<float> d(-k8pi, k8pi);
  Worst ws, wc;
  double abs_s = 0.0, abs_c = 0.0;
  for (int i = 0; i < kCases; ++i) {
    const float x = i < 64 ? static_cast<float>(i - 32) * 0.78539816f : d(gen);
    float s, c;
    hk::sincos_f32(x, &s, &c);
    REQUIRE(bits(s) == bits(hk::sin_f32(x)));
    REQUIRE(bits(c) == bits(hk::cos_f32(x)));
    const double rs = std::sin(static_cast<double>(x));
    const double rc = std::cos(static_cast<double>(x));
    if (std::fabs(rs) >= 0x1p-5) ws.add(ulp_error(s, rs), x);
    else abs_s = std::max(abs_s, std::fabs(s - rs));
    if (std::fabs(rc) >= 0x1p-5) wc.add(ulp_error(c, rc), x);
    else abs_c = std::max(abs_c, std::fabs(c - rc));
  }
  report("sin", ws);
  report("cos", wc);
  std::printf("detmath sin/cos near zeros max abs error %.3g / %.3g (2^-24 = %.3g)\n", abs_s, abs_c, 0x1p-24);
  REQUIRE(ws.ulp <= 2.0);
  REQUIRE(wc.ulp <= 2.0);
  REQUIRE(abs_s <= 0x1p-24);
  REQUIRE(abs_c <= 0x1p-24);
  // Small arguments over every binade: sin(x) ~ x stays accurate relatively.
  Worst wt = sweep_bits([](float x) { return hk::sin_f32(x); },
                        [](double x) { return std::sin(x); }, 0u, 0x3f490fdau, true, 11);
  report("sin(small)", wt);
  REQUIRE(wt.ulp <= 2.0);
  // Larger arguments up to 8192 (the reduction's exact range): absolute error.
  std::uniform_real_distribution<float> dl(-8192.0f, 8192.0f);
  double abs_l = 0.0;
  for (int i = 0; i < kCases / 4; ++i) {
    const float x = dl(gen);
    abs_l = std::max(abs_l, std::fabs(hk::sin_f32(x) - std::sin(static_cast<double>(x))));
    abs_l = std::max(abs_l, std::fabs(hk::cos_f32(x) - std::cos(static_cast<double>(x))));
  }
  std::printf("detmath sin/cos |x|<=8192 max abs error %.3g\n", abs_l);
  REQUIRE(abs_l <= 0x1p-23);
  CHECK(std::isnan(hk::sin_f32(INFINITY)));
  CHECK(std::isnan(hk::cos_f32(-INFINITY)));
  CHECK(std::isnan(hk::sin_f32(std::numeric_limits<float>::quiet_NaN())));
  CHECK(bits(hk::sin_f32(-0.0f)) == bits(-0.0f));
  CHECK(hk::cos_f32(0.0f) == 1.0f);
  CHECK(hk::sin_f32(0x1p-140f) == 0x1p-140f);
  for (float x : {1e6f, 3e7f, 1e20f, 3.4e38f, -3.4e38f}) {  // bounded, never UB
    CHECK(std::fabs(hk::sin_f32(x)) <= 1.0f);
    CHECK(std::fabs(hk::cos_f32(x)) <= 1.0f);
  }
}

TEST_CASE("acos_f32 accuracy, clamping and special values", "[detmath]") {
  auto f = [](float x) { return hk::acos_f32(x); };
  auto r = [](double x) { return std::acos(x); };
  Worst w = sweep_uniform(f, r, -1.0f, 1.0f, 12);
  Worst w2 = sweep_bits(f, r, 0u, 0x3f800000u, true, 13);  // every binade of |x| <= 1
  report("acos", w);
  report("acos(bits)", w2);
  REQUIRE(w.ulp <= 1.0);
  REQUIRE(w2.ulp <= 1.0);
  CHECK(hk::acos_f32(1.0f) == 0.0f);
  CHECK(hk::acos_f32(1.0000001f) == 0.0f);
  CHECK(hk::acos_f32(5.0f) == 0.0f);
  CHECK(hk::acos_f32(-1.0f) == 3.14159274f);
  CHECK(hk::acos_f32(-1.0000001f) == 3.14159274f);
  CHECK(hk::acos_f32(-INFINITY) == 3.14159274f);
  CHECK(hk::acos_f32(0.0f) == 1.57079637f);
  CHECK(std::isnan(hk::acos_f32(std::numeric_limits<float>::quiet_NaN())));
}

TEST_CASE("atan2_f32 accuracy and special values", "[detmath]") {
  std::mt19937 gen(14);
  std::uniform_real_distribution<float> d(-4.0f, 4.0f);
  std::uniform_int_distribution<uint32_t> db(0u, 0x7f7fffffu);
  Worst w;
  for (int i = 0; i < kCases; ++i) {
    float y, x;
    if (i & 1) {
      y = d(gen);
      x = d(gen);
    } else {  // magnitudes across every binade, all four quadrants
      y = from_bits(db(gen) | ((i & 2) ? 0x80000000u : 0u));
      x = from_bits(db(gen) | ((i & 4) ? 0x80000000u : 0u));
    }
    w.add(ulp_error(hk::atan2_f32(y, x), std::atan2(static_cast<double>(y), static_cast<double>(x))), y);
  }
  report("atan2", w);
  REQUIRE(w.ulp <= 2.0);
  const float pi = 3.14159274f;
  CHECK(hk::atan2_f32(0.0f, 1.0f) == 0.0f);
  CHECK(bits(hk::atan2_f32(-0.0f, 1.0f)) == bits(-0.0f));
  CHECK(hk::atan2_f32(0.0f, -1.0f) == pi);
  CHECK(hk::atan2_f32(-0.0f, -1.0f) == -pi);
  CHECK(hk::atan2_f32(1.0f, 0.0f) == pi * 0.5f);
  CHECK(hk::atan2_f32(-1.0f, 0.0f) == -pi * 0.5f);
  CHECK(hk::atan2_f32(INFINITY, INFINITY) == pi * 0.25f);
  CHECK(hk::atan2_f32(-INFINITY, -INFINITY) == -3.0f * pi * 0.25f);
  CHECK(hk::atan2_f32(1.0f, INFINITY) == 0.0f);
  CHECK(hk::atan2_f32(1.0f, -INFINITY) == pi);
  CHECK(std::isnan(hk::atan2_f32(std::numeric_limits<float>::quiet_NaN(), 1.0f)));
  CHECK(std::isnan(hk::atan2_f32(1.0f, std::numeric_limits<float>::quiet_NaN())));
}

TEST_CASE("sqrt_f32 is IEEE sqrt", "[detmath]") {
  std::mt19937 gen(15);
  std::uniform_int_distribution<uint32_t> db(0u, 0x7f800000u);
  for (int i = 0; i < kCases; ++i) {
    const float x = from_bits(db(gen));
    REQUIRE(bits(hk::sqrt_f32(x)) == bits(std::sqrt(x)));  // correctly rounded on both
  }
  CHECK(std::isnan(hk::sqrt_f32(-1.0f)));
  CHECK(bits(hk::sqrt_f32(-0.0f)) == bits(-0.0f));
}

TEST_CASE("detmath output bits are the same on every build", "[detmath][golden]") {
  // Hash of 6 x 20000 outputs; the constant was computed on x86-64 and
  // reproduced by the aarch64 cross build under qemu.
  uint64_t h = 0xcbf29ce484222325ull;
  uint32_t state = 12345u;
  for (int i = 0; i < 20000; ++i) {
    state = state * 1664525u + 1013904223u;  // fixed LCG: the inputs are the same everywhere
    const float u = static_cast<float>(state >> 8) * 0x1p-24f;  // [0, 1)
    const float x = (u - 0.5f) * 60.0f;
    float s, c;
    hk::sincos_f32(x, &s, &c);
    h = fnv1a(h, bits(hk::exp_f32(x)));
    h = fnv1a(h, bits(hk::log_f32(u * 100.0f)));
    h = fnv1a(h, bits(hk::log1p_f32(u * 3.0f - 0.99f)));
    h = fnv1a(h, bits(s));
    h = fnv1a(h, bits(c));
    h = fnv1a(h, bits(hk::acos_f32(u * 2.0f - 1.0f)));
    h = fnv1a(h, bits(hk::atan2_f32(x, u - 0.3f)));
  }
  std::printf("detmath golden hash 0x%016llx\n", static_cast<unsigned long long>(h));
  CHECK(h == 0x315b5eda8e948823ull);
}
