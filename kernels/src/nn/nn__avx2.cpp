// AVX2 conv2d / fc (no FMA: compiled with -mavx2 only): 8 lanes across
// output channels, 6 pixels x 16 channels per tile.
#include "nn_tile.h"
#include "simd/avx2.h"

namespace hbeo::kernels {

void conv2d_f32__avx2(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VAvx2, 6, 2>(s, in, w, bias, act, out);
}

void fc_f32__avx2(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VAvx2, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
