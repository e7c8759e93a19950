// Counter-based random numbers: Philox4x32-10 (Salmon et al., "Parallel random
// numbers: as easy as 1, 2, 3", SC'11), constants as in Random123.
// Every value is a pure function of (seed, stream, index); there is no state.
#include "hbeo/kernels/rng.h"

#include "hbeo/kernels/detmath.h"

namespace hbeo::kernels {
namespace {

constexpr uint32_t kPhiloxM0 = 0xD2511F53u;
constexpr uint32_t kPhiloxM1 = 0xCD9E8D57u;
constexpr uint32_t kPhiloxW0 = 0x9E3779B9u;  // golden ratio
constexpr uint32_t kPhiloxW1 = 0xBB67AE85u;  // sqrt(3) - 1
constexpr float kTwoPi = 6.28318548f;

inline void mulhilo(uint32_t a, uint32_t b, uint32_t* hi, uint32_t* lo) {
  const uint64_t p = static_cast<uint64_t>(a) * static_cast<uint64_t>(b);
  *hi = static_cast<uint32_t>(p >> 32);
  *lo = static_cast<uint32_t>(p);
}

}  // namespace

Philox4 philox4x32_10(uint32_t c0, uint32_t c1, uint32_t c2, uint32_t c3,
                      uint32_t k0, uint32_t k1) {
  for (int round = 0; round < 10; ++round) {
    if (round > 0) {  // Weyl key schedule between rounds
      k0 += kPhiloxW0;
      k1 += kPhiloxW1;
    }
    uint32_t hi0, lo0, hi1, lo1;
    mulhilo(kPhiloxM0, c0, &hi0, &lo0);
    mulhilo(kPhiloxM1, c2, &hi1, &lo1);
    const uint32_t n0 = hi1 ^ c1 ^ k0;
    const uint32_t n2 = hi0 ^ c3 ^ k1;
    c0 = n0;
    c1 = lo1;
    c2 = n2;
    c3 = lo0;
  }
  return Philox4{{c0, c1, c2, c3}};
}

// Counter = (index low, index high, stream, 0), key = (seed low, seed high):
// streams and indices never collide, and counter word 3 is free for callers
// that need more than four words per index.
Philox4 rng_bits(uint64_t seed, uint32_t stream, uint64_t index) {
  return philox4x32_10(static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32), stream,
                       0u, static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32));
}

float rng_uniform01(uint32_t word) {
  // 24 bits fill the float mantissa exactly: every value is k 2^-24, k < 2^24.
  return static_cast<float>(word >> 8) * 0x1p-24f;
}

void rng_normal2(uint64_t seed, uint32_t stream, uint64_t index, float out[2]) {
  const Philox4 b = rng_bits(seed, stream, index);
  // u1 in (0, 1] so the log is finite: |normal| <= sqrt(-2 ln 2^-24) = 5.77.
  const float u1 = static_cast<float>((b.v[0] >> 8) + 1u) * 0x1p-24f;
  const float u2 = rng_uniform01(b.v[1]);
  const float r = sqrt_f32(-2.0f * log_f32(u1));
  float s, c;
  sincos_f32(kTwoPi * u2, &s, &c);
  out[0] = r * c;
  out[1] = r * s;
}

void rng_uniform_quat(uint64_t seed, uint32_t stream, uint64_t index, float q[4]) {
  // Shoemake, "Uniform random rotations" (Graphics Gems III, 1992).
  const Philox4 b = rng_bits(seed, stream, index);
  const float u1 = rng_uniform01(b.v[0]);
  const float u2 = rng_uniform01(b.v[1]);
  const float u3 = rng_uniform01(b.v[2]);
  const float r1 = sqrt_f32(1.0f - u1);
  const float r2 = sqrt_f32(u1);
  float s1, c1, s2, c2;
  sincos_f32(kTwoPi * u2, &s1, &c1);
  sincos_f32(kTwoPi * u3, &s2, &c2);
  float w = r2 * c2, x = r1 * s1, y = r1 * c1, z = r2 * s2;
  // Renormalise (rounding leaves |q| a few ulp off 1), then pick the w >= 0 cover.
  const float inv = 1.0f / sqrt_f32(((w * w + x * x) + y * y) + z * z);
  const float sgn = w < 0.0f ? -inv : inv;
  q[0] = w * sgn;
  q[1] = x * sgn;
  q[2] = y * sgn;
  q[3] = z * sgn;
}

}  // namespace hbeo::kernels
