// Shape decode (paper eq. 2): every variant bit-identical to the reference
// over random d / voxel counts (tails of every length), and the reference
// against a double-precision sum within the float forward-error bound.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/isa.h"

using namespace hbeo::kernels;

namespace {

using DecodeFn = void (*)(int, int, const int8_t*, const float*, const float*,
                          const float*, float*);

std::vector<std::pair<const char*, DecodeFn>> variants() {
  std::vector<std::pair<const char*, DecodeFn>> v;
#if defined(HBEO_ARCH_X86)
  v.push_back({"sse2", decode_s8_f32__sse2});
  if (isa_available(Isa::kAvx2)) v.push_back({"avx2", decode_s8_f32__avx2});
#endif
#if defined(HBEO_ARCH_ARM)
  v.push_back({"neon", decode_s8_f32__neon});
#endif
  return v;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

void check_case(std::mt19937& rng, int d, int n_vox, bool with_mean) {
  std::vector<int8_t> basis((size_t)d * n_vox);
  std::vector<float> scale(d), coeff(d), mean(n_vox);
  for (auto& b : basis) b = static_cast<int8_t>(int(rng() % 256) - 128);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (auto& s : scale) s = 0.01f * (1.0f + u(rng));
  for (auto& c : coeff) c = 3.0f * u(rng);
  for (auto& m : mean) m = u(rng);
  const float* mp = with_mean ? mean.data() : nullptr;

  // Guard floats on both sides catch writes out of bounds.
  std::vector<float> ref(n_vox + 2, 777.0f);
  decode_s8_f32_ref(d, n_vox, basis.data(), scale.data(), mp, coeff.data(), ref.data() + 1);
  REQUIRE(ref[0] == 777.0f);
  REQUIRE(ref[n_vox + 1] == 777.0f);
  for (int v = 0; v < n_vox; ++v) {
    double acc = mp ? mean[v] : 0.0, mag = std::fabs(acc);
    for (int j = 0; j < d; ++j) {
      const double t = double(basis[(size_t)j * n_vox + v]) * (double(scale[j]) * coeff[j]);
      acc += t;
      mag += std::fabs(t);
    }
    // c_j rounds once, each product once, each add once: (d + 3) u sum|t|.
    REQUIRE(std::fabs(ref[v + 1] - acc) <= (d + 3) * 0x1p-24 * mag + 1e-30);
  }
  for (auto& [name, fn] : variants()) {
    std::vector<float> got(n_vox + 2, 777.0f);
    fn(d, n_vox, basis.data(), scale.data(), mp, coeff.data(), got.data() + 1);
    INFO(name << " d " << d << " n_vox " << n_vox << " mean " << with_mean);
    REQUIRE(same_bits(got, ref));
  }
  for (Isa isa : {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (!isa_force(isa)) continue;
    std::vector<float> got(n_vox + 2, 777.0f);
    decode_s8_f32(d, n_vox, basis.data(), scale.data(), mp, coeff.data(), got.data() + 1);
    INFO("dispatch " << isa_name(isa));
    REQUIRE(same_bits(got, ref));
  }
}

}  // namespace

TEST_CASE("decode: variants bit-identical to the reference, reference near double", "[decode]") {
  std::mt19937 rng(2024);
  for (int t = 0; t < 1200; ++t) {
    const int d = 1 + int(rng() % 70);
    const int n_vox = 1 + int(rng() % (rng() % 4 == 0 ? 1500 : 150));
    check_case(rng, d, n_vox, rng() % 4 != 0);
  }
  // The default model: d = 64 over 32^3 voxels (weights-format.md).
  check_case(rng, 64, 32 * 32 * 32, true);
  isa_force(isa_available(Isa::kAvx2) ? Isa::kAvx2
            : isa_available(Isa::kNeon) ? Isa::kNeon : Isa::kScalar);
}

TEST_CASE("decode: extreme int8 values and bad arguments", "[decode]") {
  // -128 and 127 must convert exactly in every variant.
  const int n = 37;
  std::vector<int8_t> basis(2 * n);
  for (int v = 0; v < n; ++v) {
    basis[v] = v % 2 ? int8_t{-128} : int8_t{127};
    basis[n + v] = static_cast<int8_t>(v - 18);
  }
  const float scale[2] = {1.0f, 1.0f}, coeff[2] = {1.0f, 0.0f};
  for (auto& [name, fn] : variants()) {
    std::vector<float> out(n);
    fn(2, n, basis.data(), scale, nullptr, coeff, out.data());
    for (int v = 0; v < n; ++v) REQUIRE(out[v] == (v % 2 ? -128.0f : 127.0f));
  }
  std::vector<float> out(n, 5.0f);
  decode_s8_f32(0, n, basis.data(), scale, nullptr, coeff, out.data());
  decode_s8_f32(2, -1, basis.data(), scale, nullptr, coeff, out.data());
  decode_s8_f32(2, n, nullptr, scale, nullptr, coeff, out.data());
  decode_s8_f32(2, n, basis.data(), nullptr, nullptr, coeff, out.data());
  decode_s8_f32(2, n, basis.data(), scale, nullptr, nullptr, out.data());
  for (float v : out) REQUIRE(v == 5.0f);
}

TEST_CASE("decode: golden output bits, the same on every build", "[decode][golden]") {
  // Integer-only input generation; the hash comes from the x86-64 reference.
  const int d = 19, n = 1001;
  uint32_t st = 7;
  auto next = [&st]() { st = st * 1664525u + 1013904223u; return st >> 8; };
  std::vector<int8_t> basis((size_t)d * n);
  std::vector<float> scale(d), coeff(d), mean(n), out(n);
  for (auto& b : basis) b = static_cast<int8_t>(next() & 0xffu);
  for (auto& s : scale) s = static_cast<float>(next() & 0xffffu) * 0x1p-22f;
  for (auto& c : coeff) c = (static_cast<float>(next() & 0xffffffu) - 8388608.0f) * 0x1p-21f;
  for (auto& m : mean) m = (static_cast<float>(next() & 0xffffffu) - 8388608.0f) * 0x1p-23f;
  decode_s8_f32(d, n, basis.data(), scale.data(), mean.data(), coeff.data(), out.data());
  uint64_t h = 1469598103934665603ull;
  for (float f : out) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int b = 0; b < 4; ++b) h = (h ^ ((u >> (8 * b)) & 0xffu)) * 1099511628211ull;
  }
  CHECK(h == 0xc419c411999c67a4ull);
}
