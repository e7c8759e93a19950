// NEON shape decode: 4 voxels per vector, vmulq + vaddq (no vmlaq: it
// would fuse and change the bits).
#include <arm_neon.h>

#include <cstring>

#include "decode_tile.h"
#include "hbeo/kernels/decode.h"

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
  static reg load_s8(const int8_t* p) {
    int32_t raw;
    std::memcpy(&raw, p, 4);  // exactly 4 bytes: never reads past the row
    const int8x8_t b = vreinterpret_s8_s32(vdup_n_s32(raw));
    const int16x4_t h = vget_low_s16(vmovl_s8(b));
    return vcvtq_f32_s32(vmovl_s16(h));
  }
};

}  // namespace

void decode_s8_f32__neon(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out) {
  decode_simd<VNeon, 8>(d, n_vox, basis, scale, mean, coeff, out);
}

}  // namespace hbeo::kernels
