// SSE2 conv2d / fc: 4 lanes across output channels, 4 pixels x 8 channels
// per tile (8 accumulators + 2 weight vectors of the 16 xmm registers).
#include <emmintrin.h>

#include "nn_tile.h"

namespace hbeo::kernels {
namespace {

struct VSse2 {
  using reg = __m128;
  static constexpr int W = 4;
  static reg zero() { return _mm_setzero_ps(); }
  static reg set1(float v) { return _mm_set1_ps(v); }
  static reg load(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, reg v) { _mm_storeu_ps(p, v); }
  static reg add(reg a, reg b) { return _mm_add_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm_mul_ps(a, b); }
  // maxps(a, 0) returns 0 unless a > 0: the reference's (a > 0 ? a : 0).
  static reg relu(reg a) { return _mm_max_ps(a, _mm_setzero_ps()); }
};

}  // namespace

void conv2d_f32__sse2(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VSse2, 4, 2>(s, in, w, bias, act, out);
}

void fc_f32__sse2(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VSse2, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
