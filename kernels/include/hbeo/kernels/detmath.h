// Deterministic float math: own polynomials, no libm, the same bits on every
// build (compile with -ffp-contract=off). sqrt is IEEE (correctly rounded).
// Measured max ULP error against glibc in double over >= 2^20 random inputs
// each (tests/kernels/detmath_test.cpp asserts these bounds; x86-64 and
// aarch64 give identical bits):
//   exp_f32   : 0.89 ULP on [-87.3, 88.7]; subnormal results within 1 ulp
//               (2^-149); x >= 88.7228394 -> +inf, x <= -103.972084 -> 0
//   log_f32   : 0.78 ULP on all positive floats, denormals included
//   log1p_f32 : 0.79 ULP on (-1, inf)
//   sin/cos   : 1.49 ULP on [-8pi, 8pi] where |result| >= 2^-5, absolute
//               2.1e-9 near zeros (< 2^-24); absolute 7.8e-8 up to |x| = 8192
//               (the exact range of the Cody-Waite reduction); |x| > 2^22 is
//               treated as 0 (no meaningful phase); results stay in [-1, 1]
//   acos_f32  : 0.90 ULP on [-1, 1]
//   atan2_f32 : 1.40 ULP over all quadrants and magnitudes
// Special values follow C99 Annex F (NaN in -> NaN out, +-inf, +-0), except
// acos, which clamps |x| > 1 (including +-inf) to +-1.
#pragma once

namespace hbeo::kernels {

float exp_f32(float x);    // overflow -> +inf, underflow -> 0, NaN -> NaN
float log_f32(float x);    // x<0 or NaN -> NaN, 0 -> -inf
float sin_f32(float x);
float cos_f32(float x);
void sincos_f32(float x, float* s, float* c);
float acos_f32(float x);   // clamps |x|>1 to +-1 (geodesic angles need that)
float atan2_f32(float y, float x);
float sqrt_f32(float x);   // IEEE sqrt
float log1p_f32(float x);

}  // namespace hbeo::kernels
