// Deterministic float math (skeleton; polynomials follow).
#include "hbeo/kernels/detmath.h"

namespace hbeo::kernels {

float exp_f32(float) { return 0.0f; }
float log_f32(float) { return 0.0f; }
float log1p_f32(float) { return 0.0f; }
float sin_f32(float) { return 0.0f; }
float cos_f32(float) { return 1.0f; }
void sincos_f32(float, float* s, float* c) { *s = 0.0f; *c = 1.0f; }
float acos_f32(float) { return 0.0f; }
float atan2_f32(float, float) { return 0.0f; }
float sqrt_f32(float x) { return __builtin_sqrtf(x); }

}  // namespace hbeo::kernels
