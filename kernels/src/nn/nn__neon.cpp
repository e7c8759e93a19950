// NEON conv2d / fc: 4 lanes across output channels, 4 pixels x 16 channels
// per tile.
#include "nn_tile.h"
#include "simd/neon.h"

namespace hbeo::kernels {

void conv2d_f32__neon(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VNeon, 4, 4>(s, in, w, bias, act, out);
}

void fc_f32__neon(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VNeon, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
