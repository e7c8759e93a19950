// Deterministic float math. Every function is plain IEEE float arithmetic
// (+, -, *, /, sqrt) in a fixed order, so with -ffp-contract=off it gives the
// same bits on x86-64 and aarch64 at any optimisation level. No libm.
//
// The reductions and polynomial coefficients of exp, log, log1p, acos and
// atan/atan2 follow Sun's fdlibm float versions (as carried by FreeBSD and
// musl; "Developed at SunPro ... Permission to use, copy, modify, and
// distribute this software is freely granted, provided that this notice is
// preserved."). sin/cos use a three-part Cody-Waite reduction by pi/2 and the
// Cephes single-precision minimax polynomials on [-pi/4, pi/4].
#include "hbeo/kernels/detmath.h"

#include <cstdint>

namespace hbeo::kernels {
namespace {

inline uint32_t bits_of(float x) {
  uint32_t u;
  __builtin_memcpy(&u, &x, sizeof u);
  return u;
}

inline float float_of(uint32_t u) {
  float x;
  __builtin_memcpy(&x, &u, sizeof x);
  return x;
}

inline bool is_nan(float x) { return (bits_of(x) & 0x7fffffffu) > 0x7f800000u; }

inline float abs_f(float x) { return float_of(bits_of(x) & 0x7fffffffu); }

// y * 2^n for n in [-151, 128] with one final rounding (musl scalbnf).
inline float scale_pow2(float y, int n) {
  if (n > 127) {
    y *= 0x1p127f;
    n -= 127;
    if (n > 127) n = 127;
  } else if (n < -126) {
    // Two steps keep the intermediate normal, so only the last multiply rounds.
    y *= 0x1p-126f * 0x1p24f;
    n += 126 - 24;
    if (n < -126) n = -126;
  }
  return y * float_of(static_cast<uint32_t>(0x7f + n) << 23);
}

constexpr float kLn2Hi = 6.9313812256e-01f;  // 0x3f317180, k*ln2_hi exact
constexpr float kLn2Lo = 9.0580006145e-06f;  // 0x3717f7d1
constexpr float kLg1 = 0xaaaaaa.0p-24f;      // 0.66666662693
constexpr float kLg2 = 0xccce13.0p-25f;      // 0.40000972152
constexpr float kLg3 = 0x91e9ee.0p-25f;      // 0.28498786688
constexpr float kLg4 = 0xf89e26.0p-26f;      // 0.24279078841

// log(1+f) - f + f^2/2 split as s*(hfsq+R) with s = f/(2+f) (fdlibm k_logf).
inline float log_tail(float f, float* hfsq_out) {
  const float s = f / (2.0f + f);
  const float z = s * s;
  const float w = z * z;
  const float t1 = w * (kLg2 + w * kLg4);
  const float t2 = z * (kLg1 + w * kLg3);
  const float r = t2 + t1;
  const float hfsq = 0.5f * f * f;
  *hfsq_out = hfsq;
  return s * (hfsq + r);
}

// sin and cos of r in [-pi/4, pi/4] (Cephes sinf/cosf minimax coefficients).
inline float sin_poly(float r) {
  const float z = r * r;
  return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
}
inline float cos_poly(float r) {
  const float z = r * r;
  return ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) *
             z * z -
         0.5f * z + 1.0f;
}

// One reduction shared by sin, cos and sincos, so all three agree bit for bit.
inline void sincos_core(float x, float* s_out, float* c_out) {
  if (is_nan(x) || abs_f(x) == __builtin_inff()) {
    *s_out = x - x;
    *c_out = x - x;
    return;
  }
  const bool neg = (bits_of(x) >> 31) != 0;
  float ax = abs_f(x);
  // Beyond 2^22 a float has no meaningful phase at this reduction's precision
  // (DESIGN.md inputs are angles of a few pi); treated as 0 so nothing is UB.
  if (ax > 0x1p22f) ax = 0.0f;
  // pi/2 = kP1 + kP2 + kP3; kP1 and kP2 have few bits so j*kP1, j*kP2 are exact
  // for j < 2^13 (|x| <= ~8192), the range this reduction is accurate on.
  constexpr float kP1 = 1.5703125f;
  constexpr float kP2 = 4.837512969970703125e-4f;
  constexpr float kP3 = 7.54978995489188216e-8f;
  const int32_t j = static_cast<int32_t>(ax * 0.636619772367581343f + 0.5f);
  const float fj = static_cast<float>(j);
  const float r = ((ax - fj * kP1) - fj * kP2) - fj * kP3;
  const float sr = sin_poly(r);
  const float cr = cos_poly(r);
  float s, c;
  switch (j & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
  if (neg) s = -s;
  // Keep |sin|, |cos| <= 1 even where the reduction is inexact (huge |x|).
  if (s > 1.0f) s = 1.0f;
  if (s < -1.0f) s = -1.0f;
  if (c > 1.0f) c = 1.0f;
  if (c < -1.0f) c = -1.0f;
  *s_out = s;
  *c_out = c;
}

constexpr float kPio2Hi = 1.5707962513e+00f;  // 0x3fc90fda
constexpr float kPio2Lo = 7.5497894159e-08f;  // 0x33a22168
constexpr float kPiF = 3.14159274101257324f;  // nearest float to pi

// asin/acos rational kernel R(z) = (asin(s) - s) / s^3 (fdlibm e_acosf).
inline float acos_r(float z) {
  const float p = z * (1.6666586697e-01f + z * (-4.2743422091e-02f + z * -8.6563630030e-03f));
  const float q = 1.0f + z * -7.0662963390e-01f;
  return p / q;
}

// atan(x) for finite or infinite x (fdlibm s_atanf).
float atan_f32(float x) {
  static constexpr float kAtanHi[4] = {4.6364760399e-01f, 7.8539812565e-01f, 9.8279368877e-01f,
                                       1.5707962513e+00f};
  static constexpr float kAtanLo[4] = {5.0121582440e-09f, 3.7748947079e-08f, 3.4473217170e-08f,
                                       7.5497894159e-08f};
  uint32_t ix = bits_of(x);
  const bool neg = (ix >> 31) != 0;
  ix &= 0x7fffffffu;
  if (ix >= 0x4c800000u) {  // |x| >= 2^26: atan is pi/2 to float precision
    if (is_nan(x)) return x;
    return neg ? -kPiF * 0.5f : kPiF * 0.5f;
  }
  int id;
  if (ix < 0x3ee00000u) {  // |x| < 0.4375
    if (ix < 0x39800000u) return x;  // |x| < 2^-12: atan(x) rounds to x
    id = -1;
  } else {
    x = abs_f(x);
    if (ix < 0x3f980000u) {      // |x| < 1.1875
      if (ix < 0x3f300000u) {    // 7/16 <= |x| < 11/16
        id = 0;
        x = (2.0f * x - 1.0f) / (2.0f + x);
      } else {                   // 11/16 <= |x| < 19/16
        id = 1;
        x = (x - 1.0f) / (x + 1.0f);
      }
    } else if (ix < 0x401c0000u) {  // |x| < 2.4375
      id = 2;
      x = (x - 1.5f) / (1.0f + 1.5f * x);
    } else {                        // 2.4375 <= |x| < 2^26
      id = 3;
      x = -1.0f / x;
    }
  }
  const float z = x * x;
  const float w = z * z;
  const float s1 = z * (3.3333328366e-01f + w * (1.4253635705e-01f + w * 6.1687607318e-02f));
  const float s2 = w * (-1.9999158382e-01f + w * -1.0648017377e-01f);
  if (id < 0) return x - x * (s1 + s2);
  const float r = kAtanHi[id] - ((x * (s1 + s2) - kAtanLo[id]) - x);
  return neg ? -r : r;
}

}  // namespace

float exp_f32(float x) {
  if (is_nan(x)) return x;
  uint32_t hx = bits_of(x);
  const bool neg = (hx >> 31) != 0;
  hx &= 0x7fffffffu;
  if (hx >= 0x42b17218u && !neg) return __builtin_inff();  // x >= 88.7228394
  if (hx >= 0x42cff1b5u && neg) return 0.0f;               // x <= -103.972084
  constexpr float kLn2HiE = 6.9314575195e-1f;  // 0x3f317200, k*hi exact for |k| < 2^9
  constexpr float kLn2LoE = 1.4286067653e-6f;  // 0x35bfbe8e
  constexpr float kInvLn2 = 1.4426950216e+0f;
  float hi, lo;
  int k;
  if (hx > 0x3eb17218u) {    // |x| > ln2/2: reduce x = k ln2 + r, |r| <= ln2/2
    if (hx > 0x3f851592u) {  // |x| > 1.5 ln2
      k = static_cast<int>(kInvLn2 * x + (neg ? -0.5f : 0.5f));
    } else {
      k = neg ? -1 : 1;
    }
    hi = x - static_cast<float>(k) * kLn2HiE;
    lo = static_cast<float>(k) * kLn2LoE;
    x = hi - lo;
  } else if (hx > 0x39000000u) {  // |x| > 2^-13
    k = 0;
    hi = x;
    lo = 0.0f;
  } else {
    return 1.0f + x;  // exp(x) rounds to 1 + x
  }
  // Remez rational form of exp(r) (fdlibm e_expf): c = r - r^2 (P1 + r^2 P2).
  const float xx = x * x;
  const float c = x - xx * (1.6666625440e-1f + xx * -2.7667332906e-3f);
  const float y = 1.0f + (x * c / (2.0f - c) - lo + hi);
  if (k == 0) return y;
  return scale_pow2(y, k);
}

float log_f32(float x) {
  uint32_t ix = bits_of(x);
  int k = 0;
  if (ix < 0x00800000u || (ix >> 31) != 0) {  // x < 2^-126, or sign set
    if ((ix << 1) == 0) return -__builtin_inff();  // log(+-0) = -inf
    if ((ix >> 31) != 0) return __builtin_nanf("");  // x < 0 or -NaN
    k -= 25;  // subnormal: scale into the normal range
    x *= 0x1p25f;
    ix = bits_of(x);
  } else if (ix >= 0x7f800000u) {
    return x;  // +inf or NaN
  } else if (ix == 0x3f800000u) {
    return 0.0f;
  }
  // Reduce x to m in [sqrt(2)/2, sqrt(2)), x = m 2^k.
  ix += 0x3f800000u - 0x3f3504f3u;
  k += static_cast<int>(ix >> 23) - 0x7f;
  ix = (ix & 0x007fffffu) + 0x3f3504f3u;
  const float f = float_of(ix) - 1.0f;
  float hfsq;
  const float t = log_tail(f, &hfsq);
  const float dk = static_cast<float>(k);
  return t + dk * kLn2Lo - hfsq + f + dk * kLn2Hi;
}

float log1p_f32(float x) {
  const uint32_t ix = bits_of(x);
  int k = 1;
  float f = 0.0f, c = 0.0f;
  if (ix < 0x3ed413d0u || (ix >> 31) != 0) {  // 1+x < sqrt(2)+
    if (ix >= 0xbf800000u) {                  // x <= -1 or -NaN
      if (x == -1.0f) return -__builtin_inff();
      return __builtin_nanf("");
    }
    if ((ix << 1) < (0x33800000u << 1)) return x;  // |x| < 2^-24: log1p(x) rounds to x
    if (ix <= 0xbe95f619u) {  // sqrt(2)/2- <= 1+x < sqrt(2)+: no reduction
      k = 0;
      c = 0.0f;
      f = x;
    }
  } else if (ix >= 0x7f800000u) {
    return x;  // +inf or NaN
  }
  if (k != 0) {
    const float u = 1.0f + x;
    uint32_t iu = bits_of(u);
    iu += 0x3f800000u - 0x3f3504f3u;
    k = static_cast<int>(iu >> 23) - 0x7f;
    // c = log(1+x) - log(u), the rounding error of 1+x, to first order.
    if (k < 25) {
      c = k >= 2 ? 1.0f - (u - x) : x - (u - 1.0f);
      c /= u;
    } else {
      c = 0.0f;
    }
    iu = (iu & 0x007fffffu) + 0x3f3504f3u;
    f = float_of(iu) - 1.0f;
  }
  float hfsq;
  const float t = log_tail(f, &hfsq);
  const float dk = static_cast<float>(k);
  return t + (dk * kLn2Lo + c) - hfsq + f + dk * kLn2Hi;
}

float sin_f32(float x) {
  float s, c;
  sincos_core(x, &s, &c);
  return s;
}

float cos_f32(float x) {
  float s, c;
  sincos_core(x, &s, &c);
  return c;
}

void sincos_f32(float x, float* s, float* c) { sincos_core(x, s, c); }

float acos_f32(float x) {
  if (is_nan(x)) return x;
  if (x >= 1.0f) return 0.0f;   // clamp: rounding noise past 1 means angle 0
  if (x <= -1.0f) return kPiF;  // and past -1 means angle pi
  const uint32_t hx = bits_of(x);
  const uint32_t ix = hx & 0x7fffffffu;
  if (ix < 0x3f000000u) {  // |x| < 0.5
    if (ix <= 0x32800000u) return kPio2Hi + kPio2Lo;  // |x| < 2^-26
    return kPio2Hi - (x - (kPio2Lo - x * acos_r(x * x)));
  }
  if ((hx >> 31) != 0) {  // x < -0.5: acos(x) = pi - 2 asin(sqrt((1+x)/2))
    const float z = (1.0f + x) * 0.5f;
    const float s = __builtin_sqrtf(z);
    const float w = acos_r(z) * s - kPio2Lo;
    return 2.0f * (kPio2Hi - (s + w));
  }
  // x > 0.5: acos(x) = 2 asin(sqrt((1-x)/2)), with s split as df + c for accuracy.
  const float z = (1.0f - x) * 0.5f;
  const float s = __builtin_sqrtf(z);
  const float df = float_of(bits_of(s) & 0xfffff000u);
  const float c = (z - df * df) / (s + df);
  const float w = acos_r(z) * s + c;
  return 2.0f * (df + w);
}

float atan2_f32(float y, float x) {
  constexpr float kPiLo = -8.7422776573e-08f;  // pi - kPiF
  if (is_nan(x) || is_nan(y)) return x + y;
  uint32_t ix = bits_of(x);
  uint32_t iy = bits_of(y);
  if (ix == 0x3f800000u) return atan_f32(y);  // x == 1
  const uint32_t m = ((iy >> 31) & 1u) | ((ix >> 30) & 2u);  // 2*sign(x) + sign(y)
  ix &= 0x7fffffffu;
  iy &= 0x7fffffffu;
  if (iy == 0) {
    switch (m) {
      case 0:
      case 1: return y;  // atan2(+-0, +x) = +-0
      case 2: return kPiF;
      default: return -kPiF;
    }
  }
  if (ix == 0) return (m & 1u) ? -kPiF * 0.5f : kPiF * 0.5f;
  if (ix == 0x7f800000u) {
    if (iy == 0x7f800000u) {
      switch (m) {
        case 0: return kPiF * 0.25f;
        case 1: return -kPiF * 0.25f;
        case 2: return 3.0f * kPiF * 0.25f;
        default: return -3.0f * kPiF * 0.25f;
      }
    }
    switch (m) {
      case 0: return 0.0f;
      case 1: return -0.0f;
      case 2: return kPiF;
      default: return -kPiF;
    }
  }
  if (ix + (26u << 23) < iy || iy == 0x7f800000u) return (m & 1u) ? -kPiF * 0.5f : kPiF * 0.5f;
  float z;
  if ((m & 2u) && iy + (26u << 23) < ix) {
    z = 0.0f;  // |y/x| < 2^-26 with x < 0: the result is +-pi
  } else {
    z = atan_f32(abs_f(y / x));
  }
  switch (m) {
    case 0: return z;
    case 1: return -z;
    case 2: return kPiF - (z - kPiLo);
    default: return (z - kPiLo) - kPiF;
  }
}

float sqrt_f32(float x) { return __builtin_sqrtf(x); }

}  // namespace hbeo::kernels
