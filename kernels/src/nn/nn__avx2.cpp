// AVX2 conv2d / fc (no FMA: compiled with -mavx2 only): 8 lanes across
// output channels, 4 pixels x 16 channels per tile.
#include <immintrin.h>

#include "nn_tile.h"

namespace hbeo::kernels {
namespace {

struct VAvx2 {
  using reg = __m256;
  static constexpr int W = 8;
  static reg zero() { return _mm256_setzero_ps(); }
  static reg set1(float v) { return _mm256_set1_ps(v); }
  static reg load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, reg v) { _mm256_storeu_ps(p, v); }
  static reg add(reg a, reg b) { return _mm256_add_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm256_mul_ps(a, b); }
  // vmaxps(a, 0) returns 0 unless a > 0: the reference's (a > 0 ? a : 0).
  static reg relu(reg a) { return _mm256_max_ps(a, _mm256_setzero_ps()); }
};

}  // namespace

void conv2d_f32__avx2(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VAvx2, 6, 2>(s, in, w, bias, act, out);
}

void fc_f32__avx2(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VAvx2, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
