// SSE2 conv2d / fc: 4 lanes across output channels, 4 pixels x 8 channels
// per tile (8 accumulators + 2 weight vectors of the 16 xmm registers).
#include "nn_tile.h"
#include "simd/sse2.h"

namespace hbeo::kernels {

void conv2d_f32__sse2(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VSse2, 4, 2>(s, in, w, bias, act, out);
}

void fc_f32__sse2(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VSse2, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
