// Deterministic float math: own polynomials, no libm, the same bits on every
// build (compile with -ffp-contract=off). sqrt is IEEE (correctly rounded).
// Measured max ULP error against glibc (double-rounded reference) is stated
// per function in the implementation's tests and repeated here:
//   exp_f32   : <= ? ULP on [-87, 88]
//   log_f32   : <= ? ULP on (0, inf)
//   sin/cos   : <= ? ULP on [-8pi, 8pi] (absolute 2^-24 near zeros)
//   acos_f32  : <= ? ULP on [-1, 1]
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
