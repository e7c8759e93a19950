// The one dispatch point (kernels/src/dispatch.cpp, isa.h): which variant
// starts (HBEO_ISA), what isa_force accepts, and that under every variant the
// CPU can run each dispatched kernel is set and gives the reference's bits.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/sdf.h"

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

const Isa kAllIsa[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon};

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Deterministic, sign-mixed values with non-trivial low bits.
std::vector<float> ramp(std::size_t n, float step) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = step * float(int(i * 37 % 23) - 11) + 0.1f;
  return v;
}

}  // namespace

// First in the file: nothing has called a kernel yet, so this is the
// variant chosen at start.
TEST_CASE("isa: HBEO_ISA names the starting variant, else the best one", "[isa]") {
  const char* env = std::getenv("HBEO_ISA");
  Isa want = Isa::kScalar;
  for (Isa i : {Isa::kAvx512, Isa::kAvx2, Isa::kNeon, Isa::kSse2}) {
    if (isa_available(i)) {
      want = i;
      break;
    }
  }
  for (Isa i : kAllIsa) {
    if (env != nullptr && std::strcmp(env, isa_name(i)) == 0 && isa_available(i)) want = i;
  }
  INFO("HBEO_ISA " << (env != nullptr ? env : "(unset)"));
  CHECK(isa_active() == want);
}

TEST_CASE("isa: force accepts exactly the available variants", "[isa]") {
  const Isa start = isa_active();
  CHECK(isa_available(Isa::kScalar));
#if defined(HBEO_ARCH_X86)
  CHECK(isa_available(Isa::kSse2));
  CHECK_FALSE(isa_available(Isa::kNeon));
#elif defined(HBEO_ARCH_ARM)
  CHECK(isa_available(Isa::kNeon));
  CHECK_FALSE(isa_available(Isa::kSse2));
  CHECK_FALSE(isa_available(Isa::kAvx2));
  CHECK_FALSE(isa_available(Isa::kAvx512));
#endif
  for (Isa i : kAllIsa) {
    REQUIRE(isa_force(start));
    INFO("isa " << isa_name(i));
    if (isa_available(i)) {
      CHECK(isa_force(i));
      CHECK(isa_active() == i);
    } else {
      CHECK_FALSE(isa_force(i));
      CHECK(isa_active() == start);  // refused: nothing changed
    }
  }
  REQUIRE(isa_force(start));
  CHECK(std::strcmp(isa_name(Isa::kAvx2), "avx2") == 0);
  CHECK(std::strcmp(isa_name(Isa::kAvx512), "avx512") == 0);
}

TEST_CASE("dispatch: every kernel of every variant's table runs and matches", "[isa]") {
  const Isa start = isa_active();
  // Sizes with vector tails for 4 and 8 lanes.
  const Conv2dShape cs{9, 7, 3, 13, 3, 1, 1};
  const auto cin = ramp(std::size_t(cs.in_h) * cs.in_w * cs.in_c, 0.25f);
  const auto cw = ramp(std::size_t(9) * cs.in_c * cs.out_c, 0.125f);
  const auto cb = ramp(std::size_t(cs.out_c), 0.5f);
  std::vector<float> conv_ref(std::size_t(cs.out_h()) * cs.out_w() * cs.out_c);
  conv2d_f32_ref(cs, cin.data(), cw.data(), cb.data(), Act::kRelu, conv_ref.data());

  const int fin = 21, fout = 19;
  const auto fx = ramp(fin, 0.25f), fw = ramp(std::size_t(fin) * fout, 0.125f), fb = ramp(fout, 0.5f);
  std::vector<float> fc_ref(fout);
  fc_f32_ref(fin, fout, fx.data(), fw.data(), fb.data(), Act::kNone, fc_ref.data());

  const int d = 5, n_vox = 45;
  std::vector<int8_t> basis(std::size_t(d) * n_vox);
  for (std::size_t i = 0; i < basis.size(); ++i) basis[i] = int8_t(int(i * 53 % 255) - 127);
  const auto scale = ramp(d, 0.01f), coeff = ramp(d, 0.3f), mean = ramp(n_vox, 0.05f);
  std::vector<float> dec_ref(n_vox);
  decode_s8_f32_ref(d, n_vox, basis.data(), scale.data(), mean.data(), coeff.data(),
                    dec_ref.data());

  const int w = 13, h = 11;
  std::vector<uint8_t> mask(std::size_t(w) * h, 0);
  for (int y = 3; y < 8; ++y)
    for (int x = 2; x < 10; ++x) mask[std::size_t(y) * w + x] = 1;
  std::vector<uint8_t> scratch(sdf_scratch_bytes(w, h));
  std::vector<float> sdf_ref(mask.size());
  REQUIRE(sdf_f32_u8_ref(mask.data(), w, h, sdf_ref.data(), scratch.data(), scratch.size()) ==
          Status::kOk);
  REQUIRE(isa_force(Isa::kScalar));
  const float frob_ref = sdf_error_frobenius(sdf_ref.data(), cin.data(), int(sdf_ref.size()));

  int ran = 0;
  for (Isa isa : kAllIsa) {
    if (!isa_force(isa)) continue;
    INFO("isa " << isa_name(isa));
    std::vector<float> got(conv_ref.size());
    conv2d_f32(cs, cin.data(), cw.data(), cb.data(), Act::kRelu, got.data());
    CHECK(same_bits(got, conv_ref));
    got.assign(fc_ref.size(), 0.0f);
    fc_f32(fin, fout, fx.data(), fw.data(), fb.data(), Act::kNone, got.data());
    CHECK(same_bits(got, fc_ref));
    got.assign(dec_ref.size(), 0.0f);
    decode_s8_f32(d, n_vox, basis.data(), scale.data(), mean.data(), coeff.data(), got.data());
    CHECK(same_bits(got, dec_ref));
    got.assign(sdf_ref.size(), 0.0f);
    REQUIRE(sdf_f32_u8(mask.data(), w, h, got.data(), scratch.data(), scratch.size()) ==
            Status::kOk);
    CHECK(same_bits(got, sdf_ref));
    const float frob = sdf_error_frobenius(sdf_ref.data(), cin.data(), int(sdf_ref.size()));
    CHECK(std::memcmp(&frob, &frob_ref, sizeof(float)) == 0);
    ++ran;
  }
#if defined(HBEO_ARCH_X86) || defined(HBEO_ARCH_ARM)
  CHECK(ran >= 2);  // scalar and the architecture's baseline at least
#endif
  REQUIRE(isa_force(start));
}
