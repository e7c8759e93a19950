// NEON conv2d / fc: 4 lanes across output channels, separate vmulq + vaddq
// (vfmaq / vmlaq would round once and break bit-identity with the reference).
#include <arm_neon.h>

#include "nn_tile.h"

namespace hbeo::kernels {
namespace {

struct VNeon {
  using reg = float32x4_t;
  static constexpr int W = 4;
  static reg zero() { return vdupq_n_f32(0.0f); }
  static reg set1(float v) { return vdupq_n_f32(v); }
  static reg load(const float* p) { return vld1q_f32(p); }
  static void store(float* p, reg v) { vst1q_f32(p, v); }
  static reg add(reg a, reg b) { return vaddq_f32(a, b); }
  static reg mul(reg a, reg b) { return vmulq_f32(a, b); }
  // vmaxq propagates NaN; select keeps the reference's (a > 0 ? a : 0).
  static reg relu(reg a) {
    const reg z = vdupq_n_f32(0.0f);
    return vbslq_f32(vcgtq_f32(a, z), a, z);
  }
};

}  // namespace

void conv2d_f32__neon(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out) {
  conv2d_simd<VNeon, 4, 4>(s, in, w, bias, act, out);
}

void fc_f32__neon(int in, int out, const float* x, const float* w,
                  const float* b, Act act, float* y) {
  fc_simd<VNeon, 8>(in, out, x, w, b, act, y);
}

}  // namespace hbeo::kernels
