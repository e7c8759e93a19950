// Network kernels: every variant bit-identical to the reference over random
// shapes (odd channels, tails, strides, padding, borders), the reference
// against an independent double-precision loop, and the small ops against
// brute force.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

const Isa kAllIsa[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon};

using ConvFn = void (*)(const Conv2dShape&, const float*, const float*,
                        const float*, Act, float*);
using FcFn = void (*)(int, int, const float*, const float*, const float*, Act,
                      float*);

// Every variant of this build that the CPU can run, by its own name, plus the
// dispatcher under each forced Isa.
std::vector<std::pair<const char*, ConvFn>> conv_variants() {
  std::vector<std::pair<const char*, ConvFn>> v;
#if defined(HBEO_ARCH_X86)
  v.push_back({"sse2", conv2d_f32__sse2});
  if (isa_available(Isa::kAvx2)) v.push_back({"avx2", conv2d_f32__avx2});
  if (isa_available(Isa::kAvx512)) v.push_back({"avx512", conv2d_f32__avx512});
#endif
#if defined(HBEO_ARCH_ARM)
  v.push_back({"neon", conv2d_f32__neon});
#endif
  return v;
}

std::vector<std::pair<const char*, FcFn>> fc_variants() {
  std::vector<std::pair<const char*, FcFn>> v;
#if defined(HBEO_ARCH_X86)
  v.push_back({"sse2", fc_f32__sse2});
  if (isa_available(Isa::kAvx2)) v.push_back({"avx2", fc_f32__avx2});
#endif
#if defined(HBEO_ARCH_ARM)
  v.push_back({"neon", fc_f32__neon});
#endif
  return v;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void fill(std::mt19937& rng, std::vector<float>& v, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  for (float& x : v) x = u(rng);
}

// Independent brute force: explicit zero-padded input, double sums, and the
// forward error bound of a float sum of n products (|err| <= n u sum|t|).
void conv_double(const Conv2dShape& s, const std::vector<float>& in,
                 const std::vector<float>& w, const std::vector<float>& b,
                 Act act, std::vector<double>& out, std::vector<double>& bound) {
  const int ph = s.in_h + 2 * s.pad, pw = s.in_w + 2 * s.pad;
  std::vector<double> padded(static_cast<size_t>(ph) * pw * s.in_c, 0.0);
  for (int y = 0; y < s.in_h; ++y)
    for (int x = 0; x < s.in_w; ++x)
      for (int c = 0; c < s.in_c; ++c)
        padded[((size_t)(y + s.pad) * pw + (x + s.pad)) * s.in_c + c] =
            in[((size_t)y * s.in_w + x) * s.in_c + c];
  const int oh = s.out_h(), ow = s.out_w();
  out.assign((size_t)oh * ow * s.out_c, 0.0);
  bound.assign(out.size(), 0.0);
  const double n_terms = double(s.kernel) * s.kernel * s.in_c + 1;
  for (int oy = 0; oy < oh; ++oy)
    for (int ox = 0; ox < ow; ++ox)
      for (int co = 0; co < s.out_c; ++co) {
        double acc = b[co], mag = std::fabs(b[co]);
        for (int ky = 0; ky < s.kernel; ++ky)
          for (int kx = 0; kx < s.kernel; ++kx)
            for (int ci = 0; ci < s.in_c; ++ci) {
              const double t =
                  padded[((size_t)(oy * s.stride + ky) * pw + ox * s.stride + kx) * s.in_c + ci] *
                  double(w[((size_t)(ky * s.kernel + kx) * s.in_c + ci) * s.out_c + co]);
              acc += t;
              mag += std::fabs(t);
            }
        const size_t i = ((size_t)oy * ow + ox) * s.out_c + co;
        out[i] = act == Act::kRelu ? (acc > 0 ? acc : 0) : acc;
        bound[i] = (n_terms + 1) * 0x1p-24 * mag + 1e-30;
      }
}

Conv2dShape random_shape(std::mt19937& rng) {
  const int ks[] = {1, 3, 5};
  Conv2dShape s{};
  for (;;) {
    s.kernel = ks[rng() % 3];
    s.stride = 1 + int(rng() % 2);
    s.pad = s.kernel == 1 ? 0 : int(rng() % 2) + (s.kernel == 5 && rng() % 4 == 0 ? 1 : 0);
    s.in_h = 1 + int(rng() % 13);
    s.in_w = 1 + int(rng() % 13);
    // Mostly small channel counts (tails of 1..7), sometimes wide ones.
    s.in_c = 1 + int(rng() % (rng() % 4 == 0 ? 40 : 9));
    s.out_c = 1 + int(rng() % (rng() % 3 == 0 ? 48 : 19));
    if (ok(conv2d_f32_validate(s))) return s;
  }
}

}  // namespace

TEST_CASE("conv2d: variants bit-identical to the reference, reference near double", "[nn][conv]") {
  std::mt19937 rng(12345);
  auto variants = conv_variants();
  int checked = 0;
  for (int t = 0; t < 1200; ++t) {
    const Conv2dShape s = random_shape(rng);
    const Act act = rng() % 2 ? Act::kRelu : Act::kNone;
    std::vector<float> in((size_t)s.in_h * s.in_w * s.in_c);
    std::vector<float> w((size_t)s.kernel * s.kernel * s.in_c * s.out_c);
    std::vector<float> b(s.out_c);
    fill(rng, in, -1.0f, 1.0f);
    fill(rng, w, -1.0f, 1.0f);
    fill(rng, b, -0.5f, 0.5f);
    const size_t n_out = (size_t)s.out_h() * s.out_w() * s.out_c;
    // One guard float after the output catches writes past the end.
    std::vector<float> ref(n_out + 1, 777.0f);
    conv2d_f32_ref(s, in.data(), w.data(), b.data(), act, ref.data());
    REQUIRE(ref[n_out] == 777.0f);
    std::vector<double> dbl, bound;
    conv_double(s, in, w, b, act, dbl, bound);
    for (size_t i = 0; i < n_out; ++i) {
      INFO("case " << t << " i " << i);
      REQUIRE(std::fabs(double(ref[i]) - dbl[i]) <= bound[i]);
    }
    for (auto& [name, fn] : variants) {
      std::vector<float> got(n_out + 1, 777.0f);
      fn(s, in.data(), w.data(), b.data(), act, got.data());
      INFO(name << " case " << t << " " << s.in_h << "x" << s.in_w << "x" << s.in_c << "->"
                << s.out_c << " k" << s.kernel << " s" << s.stride << " p" << s.pad);
      REQUIRE(same_bits(got, ref));
    }
    for (Isa isa : kAllIsa) {
      if (!isa_force(isa)) continue;
      std::vector<float> got(n_out + 1, 777.0f);
      conv2d_f32(s, in.data(), w.data(), b.data(), act, got.data());
      INFO("dispatch " << isa_name(isa));
      REQUIRE(same_bits(got, ref));
    }
    ++checked;
  }
  isa_force(isa_available(Isa::kAvx2) ? Isa::kAvx2 : isa_available(Isa::kNeon) ? Isa::kNeon : Isa::kScalar);
  CHECK(checked == 1200);
}

TEST_CASE("conv2d: default network layers bit-identical, null bias, special values", "[nn][conv]") {
  // docs/weights-format.md, hbeo-cnn-v1.
  const Conv2dShape layers[] = {{64, 64, 1, 16, 3, 1, 1},  {64, 64, 16, 32, 3, 2, 1},
                                {32, 32, 32, 64, 3, 2, 1}, {16, 16, 64, 128, 3, 2, 1},
                                {8, 8, 128, 64, 3, 2, 1}};
  std::mt19937 rng(7);
  for (const Conv2dShape& s : layers) {
    std::vector<float> in((size_t)s.in_h * s.in_w * s.in_c);
    std::vector<float> w((size_t)s.kernel * s.kernel * s.in_c * s.out_c);
    std::vector<float> b(s.out_c);
    fill(rng, in, -1.0f, 1.0f);
    fill(rng, w, -0.2f, 0.2f);
    fill(rng, b, -0.1f, 0.1f);
    // Signed zeros and infinities: ReLU must map -0 and NaN the same way.
    in[0] = -0.0f;
    in[in.size() / 2] = INFINITY;
    b[0] = -0.0f;
    const size_t n_out = (size_t)s.out_h() * s.out_w() * s.out_c;
    for (int bias_null = 0; bias_null < 2; ++bias_null) {
      for (Act act : {Act::kNone, Act::kRelu}) {
        const float* bp = bias_null ? nullptr : b.data();
        std::vector<float> ref(n_out);
        conv2d_f32_ref(s, in.data(), w.data(), bp, act, ref.data());
        for (auto& [name, fn] : conv_variants()) {
          std::vector<float> got(n_out);
          fn(s, in.data(), w.data(), bp, act, got.data());
          INFO(name << " " << s.in_c << "->" << s.out_c);
          REQUIRE(same_bits(got, ref));
        }
      }
    }
  }
}

TEST_CASE("conv2d: in_c = 1 tiles (shared-column path, borders) bit-identical", "[nn][conv]") {
  // The in_c = 1, k = 3, stride 1 rows take a path of their own (inside run
  // in column-sharing tiles of every length, border pixels one at a time);
  // k = 3 stride 2 and other kernels take the general ones. Signed zeros and
  // infinite weights make a padded tap that were added instead of skipped
  // (-0 + +0 = +0, 0 * inf = NaN) change the bits. No NaN constants: every
  // NaN is the CPU's default one, whatever the operand order of an add.
  std::mt19937 rng(4242);
  int checked = 0;
  for (int t = 0; t < 600; ++t) {
    Conv2dShape s{};
    s.in_c = 1;
    s.kernel = t % 5 == 4 ? 1 + 2 * int(rng() % 3) : 3;
    s.stride = t % 7 == 6 ? 2 : 1;
    s.pad = int(rng() % s.kernel);
    s.in_h = 1 + int(rng() % 6);
    s.in_w = 1 + int(rng() % 26);
    s.out_c = rng() % 3 == 0 ? 16 : 1 + int(rng() % 40);
    if (!ok(conv2d_f32_validate(s))) continue;
    std::vector<float> in((size_t)s.in_h * s.in_w), w((size_t)s.kernel * s.kernel * s.out_c),
        b(s.out_c);
    fill(rng, in, -1.0f, 1.0f);
    fill(rng, w, -1.0f, 1.0f);
    fill(rng, b, -0.5f, 0.5f);
    for (float& v : in) {
      if (rng() % 5 == 0) v = rng() % 2 ? -0.0f : 0.0f;
    }
    for (float& v : b) {
      if (rng() % 3 == 0) v = -0.0f;
    }
    for (float& v : w) {
      const unsigned r = rng() % 40;
      if (r == 0) v = INFINITY;
      if (r == 1) v = -INFINITY;
      if (r == 2) v = -0.0f;
    }
    const size_t n_out = (size_t)s.out_h() * s.out_w() * s.out_c;
    for (int bias_null = 0; bias_null < 2; ++bias_null) {
      const Act act = rng() % 2 ? Act::kRelu : Act::kNone;
      const float* bp = bias_null ? nullptr : b.data();
      std::vector<float> ref(n_out + 1, 777.0f);
      conv2d_f32_ref(s, in.data(), w.data(), bp, act, ref.data());
      for (auto& [name, fn] : conv_variants()) {
        std::vector<float> got(n_out + 1, 777.0f);
        fn(s, in.data(), w.data(), bp, act, got.data());
        INFO(name << " case " << t << " " << s.in_h << "x" << s.in_w << "->" << s.out_c << " k"
                  << s.kernel << " s" << s.stride << " p" << s.pad << " null bias " << bias_null);
        REQUIRE(same_bits(got, ref));
      }
      for (Isa isa : kAllIsa) {
        if (!isa_force(isa)) continue;
        std::vector<float> got(n_out + 1, 777.0f);
        conv2d_f32(s, in.data(), w.data(), bp, act, got.data());
        INFO("dispatch " << isa_name(isa) << " case " << t);
        REQUIRE(same_bits(got, ref));
      }
    }
    ++checked;
  }
  isa_force(isa_available(Isa::kAvx2) ? Isa::kAvx2 : isa_available(Isa::kNeon) ? Isa::kNeon : Isa::kScalar);
  CHECK(checked > 400);
}

TEST_CASE("conv2d: long rows (every split of a row into tiles) bit-identical", "[nn][conv]") {
  // Output rows of 1..40 columns: every remainder after the P-tiles,
  // including the ones folded into 4-tiles, with and without borders.
  std::mt19937 rng(777);
  for (int t = 0; t < 160; ++t) {
    Conv2dShape s{};
    s.kernel = t % 4 == 3 ? 1 : 3;
    s.stride = 1 + t % 2;
    s.pad = s.kernel == 1 ? 0 : int(rng() % 2);
    s.in_h = 1 + int(rng() % 4);
    s.in_w = s.kernel + int(rng() % (40 * s.stride));
    s.in_c = 2 + int(rng() % 19);
    s.out_c = 1 + int(rng() % 40);
    if (!ok(conv2d_f32_validate(s))) continue;
    std::vector<float> in((size_t)s.in_h * s.in_w * s.in_c);
    std::vector<float> w((size_t)s.kernel * s.kernel * s.in_c * s.out_c), b(s.out_c);
    fill(rng, in, -1.0f, 1.0f);
    fill(rng, w, -1.0f, 1.0f);
    fill(rng, b, -0.5f, 0.5f);
    const size_t n_out = (size_t)s.out_h() * s.out_w() * s.out_c;
    std::vector<float> ref(n_out + 1, 777.0f);
    conv2d_f32_ref(s, in.data(), w.data(), b.data(), Act::kRelu, ref.data());
    for (auto& [name, fn] : conv_variants()) {
      std::vector<float> got(n_out + 1, 777.0f);
      fn(s, in.data(), w.data(), b.data(), Act::kRelu, got.data());
      INFO(name << " case " << t << " " << s.in_h << "x" << s.in_w << "x" << s.in_c << "->"
                << s.out_c << " k" << s.kernel << " s" << s.stride << " p" << s.pad);
      REQUIRE(same_bits(got, ref));
    }
  }
}

TEST_CASE("conv2d: bad shapes are refused and nothing is written", "[nn][conv]") {
  std::vector<float> buf(4096, 1.0f), out(4096, 5.0f);
  const Conv2dShape bad[] = {
      {0, 4, 1, 1, 3, 1, 1},   {4, 4, 1, 1, 3, 0, 1},  {4, 4, 1, 1, 3, 1, 3},
      {2, 2, 1, 1, 5, 2, 0},   {4, 4, 1, 1, 0, 1, 0},  {4, 4, -1, 1, 3, 1, 1},
      {4, 4, 1, 1 << 20, 1, 1, 0}, {1 << 15, 1 << 15, 4, 1, 1, 1, 0}};
  for (const Conv2dShape& s : bad) {
    REQUIRE_FALSE(ok(conv2d_f32_validate(s)));
    conv2d_f32_ref(s, buf.data(), buf.data(), buf.data(), Act::kNone, out.data());
    for (auto& [name, fn] : conv_variants()) fn(s, buf.data(), buf.data(), buf.data(), Act::kNone, out.data());
    conv2d_f32(s, buf.data(), buf.data(), buf.data(), Act::kNone, out.data());
  }
  const Conv2dShape good{4, 4, 1, 1, 3, 1, 1};
  REQUIRE(ok(conv2d_f32_validate(good)));
  conv2d_f32(good, nullptr, buf.data(), buf.data(), Act::kNone, out.data());
  for (float v : out) REQUIRE(v == 5.0f);
  REQUIRE(fc_f32_validate(0, 3) == Status::kInvalidArgument);
  REQUIRE(fc_f32_validate(1 << 16, 1 << 16) == Status::kSizeTooLarge);
  fc_f32(0, 3, buf.data(), buf.data(), buf.data(), Act::kNone, out.data());
  for (float v : out) REQUIRE(v == 5.0f);
}

TEST_CASE("fc: variants bit-identical to the reference, reference near double", "[nn][fc]") {
  std::mt19937 rng(99);
  auto variants = fc_variants();
  std::vector<std::pair<int, int>> shapes = {{1024, 256}, {256, 103}, {1, 1}};
  for (int t = 0; t < 1200; ++t) {
    shapes.push_back({1 + int(rng() % 300), 1 + int(rng() % (rng() % 4 == 0 ? 200 : 40))});
  }
  for (auto [in, out] : shapes) {
    const Act act = rng() % 2 ? Act::kRelu : Act::kNone;
    const bool null_bias = rng() % 8 == 0;
    std::vector<float> x(in), w((size_t)in * out), b(out);
    fill(rng, x, -1.0f, 1.0f);
    fill(rng, w, -1.0f, 1.0f);
    fill(rng, b, -1.0f, 1.0f);
    const float* bp = null_bias ? nullptr : b.data();
    std::vector<float> ref(out + 1, 777.0f);
    fc_f32_ref(in, out, x.data(), w.data(), bp, act, ref.data());
    REQUIRE(ref[out] == 777.0f);
    for (int o = 0; o < out; ++o) {
      double acc = bp ? b[o] : 0.0, mag = std::fabs(acc);
      for (int i = 0; i < in; ++i) {
        const double t = double(x[i]) * w[(size_t)i * out + o];
        acc += t;
        mag += std::fabs(t);
      }
      if (act == Act::kRelu && acc < 0) acc = 0;
      REQUIRE(std::fabs(ref[o] - acc) <= (in + 2) * 0x1p-24 * mag + 1e-30);
    }
    for (auto& [name, fn] : variants) {
      std::vector<float> got(out + 1, 777.0f);
      fn(in, out, x.data(), w.data(), bp, act, got.data());
      INFO(name << " " << in << "->" << out);
      REQUIRE(same_bits(got, ref));
    }
    for (Isa isa : kAllIsa) {
      if (!isa_force(isa)) continue;
      std::vector<float> got(out + 1, 777.0f);
      fc_f32(in, out, x.data(), w.data(), bp, act, got.data());
      INFO("dispatch " << isa_name(isa));
      REQUIRE(same_bits(got, ref));
    }
  }
  isa_force(isa_available(Isa::kAvx2) ? Isa::kAvx2 : isa_available(Isa::kNeon) ? Isa::kNeon : Isa::kScalar);
}

TEST_CASE("relu, elu, maxpool, global average pool, softmax against brute force", "[nn][ops]") {
  std::mt19937 rng(3);
  for (int t = 0; t < 1000; ++t) {
    const int h = 1 + int(rng() % 9), w = 1 + int(rng() % 9), c = 1 + int(rng() % 11);
    std::vector<float> in((size_t)h * w * c);
    fill(rng, in, -4.0f, 4.0f);

    std::vector<float> r = in;
    relu_f32(int(r.size()), r.data());
    for (size_t i = 0; i < r.size(); ++i) REQUIRE(r[i] == (in[i] > 0 ? in[i] : 0.0f));

    std::vector<float> e = in;
    elu_f32(int(e.size()), 0.7f, e.data());
    for (size_t i = 0; i < e.size(); ++i) {
      const double want = in[i] > 0 ? in[i] : 0.7 * std::expm1(double(in[i]));
      REQUIRE(std::fabs(e[i] - want) <= 1e-6 + 4e-7 * std::fabs(want));
    }

    if (h >= 2 && w >= 2) {
      std::vector<float> mp((size_t)(h / 2) * (w / 2) * c);
      maxpool2x2_f32(h, w, c, in.data(), mp.data());
      for (int y = 0; y < h / 2; ++y)
        for (int x = 0; x < w / 2; ++x)
          for (int ch = 0; ch < c; ++ch) {
            float m = -INFINITY;
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx)
                m = std::max(m, in[((size_t)(2 * y + dy) * w + 2 * x + dx) * c + ch]);
            REQUIRE(mp[((size_t)y * (w / 2) + x) * c + ch] == m);
          }
    }

    std::vector<float> gap(c);
    global_avgpool_f32(h, w, c, in.data(), gap.data());
    for (int ch = 0; ch < c; ++ch) {
      double s = 0, mag = 0;
      for (int p = 0; p < h * w; ++p) {
        s += in[(size_t)p * c + ch];
        mag += std::fabs(in[(size_t)p * c + ch]);
      }
      REQUIRE(std::fabs(gap[ch] - s / (h * w)) <= (h * w + 2) * 0x1p-24 * mag / (h * w) + 1e-30);
    }

    const int n = 1 + int(rng() % 40);
    std::vector<float> lg(in.begin(), in.begin() + std::min<size_t>(n, in.size()));
    lg.resize(n, 1.5f);
    std::vector<float> sm(n);
    softmax_f32(n, lg.data(), sm.data());
    double m = lg[0];
    for (float v : lg) m = std::max(m, double(v));
    double z = 0;
    for (float v : lg) z += std::exp(v - m);
    for (int i = 0; i < n; ++i) REQUIRE(std::fabs(sm[i] - std::exp(lg[i] - m) / z) <= 1e-6);
    softmax_f32(n, lg.data(), lg.data());  // in place gives the same bits
    REQUIRE(std::memcmp(lg.data(), sm.data(), n * sizeof(float)) == 0);
  }
}

TEST_CASE("pack helpers: OIHW -> HWIO and [out][in] -> [in][out]", "[nn][pack]") {
  std::mt19937 rng(5);
  for (int t = 0; t < 1000; ++t) {
    const int oc = 1 + int(rng() % 9), ic = 1 + int(rng() % 9), k = 1 + 2 * int(rng() % 3);
    std::vector<float> oihw((size_t)oc * ic * k * k), hwio(oihw.size(), -1.0f);
    for (size_t i = 0; i < oihw.size(); ++i) oihw[i] = float(i);
    pack_conv_oihw_to_hwio(oc, ic, k, oihw.data(), hwio.data());
    for (int o = 0; o < oc; ++o)
      for (int i = 0; i < ic; ++i)
        for (int y = 0; y < k; ++y)
          for (int x = 0; x < k; ++x)
            REQUIRE(hwio[((size_t)(y * k + x) * ic + i) * oc + o] ==
                    oihw[(((size_t)o * ic + i) * k + y) * k + x]);
    std::vector<float> oi((size_t)oc * ic), io(oi.size(), -1.0f);
    for (size_t i = 0; i < oi.size(); ++i) oi[i] = float(i);
    pack_fc_oi_to_io(oc, ic, oi.data(), io.data());
    for (int o = 0; o < oc; ++o)
      for (int i = 0; i < ic; ++i) REQUIRE(io[(size_t)i * oc + o] == oi[(size_t)o * ic + i]);
  }
}

namespace {
// Inputs fixed by integer arithmetic alone (no std distribution), so the
// same bits feed every build; the output hash is then a cross-build golden.
float lcg_float(uint32_t& state) {
  state = state * 1664525u + 1013904223u;
  return static_cast<float>(static_cast<int32_t>(state >> 8) - (1 << 23)) * 0x1p-23f;
}
uint64_t fnv1a(const std::vector<float>& v) {
  uint64_t h = 1469598103934665603ull;
  for (float f : v) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int b = 0; b < 4; ++b) h = (h ^ ((u >> (8 * b)) & 0xffu)) * 1099511628211ull;
  }
  return h;
}
}  // namespace

TEST_CASE("conv2d / fc: golden output bits, the same on every build", "[nn][golden]") {
  // The values were produced by the x86-64 reference; aarch64 NEON, SSE2 and
  // AVX2 builds at any -O level must reproduce them (DESIGN.md determinism).
  const Conv2dShape s{17, 13, 16, 24, 3, 2, 1};
  uint32_t st = 1;
  std::vector<float> in((size_t)s.in_h * s.in_w * s.in_c), w((size_t)9 * s.in_c * s.out_c), b(s.out_c);
  for (float& x : in) x = lcg_float(st);
  for (float& x : w) x = lcg_float(st);
  for (float& x : b) x = lcg_float(st);
  std::vector<float> out((size_t)s.out_h() * s.out_w() * s.out_c);
  conv2d_f32(s, in.data(), w.data(), b.data(), Act::kRelu, out.data());
  CHECK(fnv1a(out) == 0x118c2e2f5b30a976ull);
  std::vector<float> x(301), fw((size_t)301 * 67), fb(67), y(67);
  for (float& v : x) v = lcg_float(st);
  for (float& v : fw) v = lcg_float(st);
  for (float& v : fb) v = lcg_float(st);
  fc_f32(301, 67, x.data(), fw.data(), fb.data(), Act::kNone, y.data());
  CHECK(fnv1a(y) == 0x22a87889fea6f2edull);
}
