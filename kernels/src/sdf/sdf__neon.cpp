// NEON variant of the signed field and the Frobenius error (sdf_simd_impl.h).
// vmulq + vaddq, never vfmaq/vmlaq: a fused multiply-add rounds once and would
// differ from the reference.
#include <arm_neon.h>

#include "sdf_simd_impl.h"

namespace hbeo::kernels {
namespace {

struct VNeon {
  using T = float32x4_t;
  static constexpr int kLanes = 4;
  static uint32x4_t u(T v) { return vreinterpretq_u32_f32(v); }
  static T f(uint32x4_t v) { return vreinterpretq_f32_u32(v); }
  static T set1(float v) { return vdupq_n_f32(v); }
  static T load(const float* p) { return vld1q_f32(p); }
  static T loadu(const float* p) { return vld1q_f32(p); }
  static void store(float* p, T v) { vst1q_f32(p, v); }
  static void storeu(float* p, T v) { vst1q_f32(p, v); }
  static T add(T a, T b) { return vaddq_f32(a, b); }
  static T sub(T a, T b) { return vsubq_f32(a, b); }
  static T mul(T a, T b) { return vmulq_f32(a, b); }
  static T min(T a, T b) { return vminq_f32(a, b); }
  static T sqrt(T a) { return vsqrtq_f32(a); }
  static T neg(T a) { return vnegq_f32(a); }
  static T gt(T a, T b) { return f(vcgtq_f32(a, b)); }
  static T and_(T m, T a) { return f(vandq_u32(u(m), u(a))); }
  static T andnot(T m, T a) { return f(vbicq_u32(u(a), u(m))); }
  static T select(T m, T a, T b) { return vbslq_f32(u(m), a, b); }
  static T iota() {
    static const float k[4] = {0.f, 1.f, 2.f, 3.f};
    return vld1q_f32(k);
  }
  static T first_lanes(int n) {
    static const int32_t k[4] = {0, 1, 2, 3};
    return f(vcltq_s32(vld1q_s32(k), vdupq_n_s32(n)));
  }
  static T mask_nonzero_u8(const uint8_t* p) {
    uint32_t word;
    std::memcpy(&word, p, 4);
    const uint8x8_t b = vreinterpret_u8_u32(vdup_n_u32(word));
    const uint32x4_t v = vmovl_u16(vget_low_u16(vmovl_u8(b)));
    return f(vtstq_u32(v, v));
  }
  static bool all_le(T a, T b) { return vminvq_u32(vcleq_f32(a, b)) != 0; }
  static float hmax(T v) { return vmaxvq_f32(v); }
};

}  // namespace

Status sdf_f32_u8__neon(const uint8_t* mask, int w, int h, float* out, void* scratch,
                        std::size_t scratch_bytes) {
  return sdf_detail::sdf_simd<VNeon>(mask, w, h, out, scratch, scratch_bytes);
}

namespace sdf_detail {
float error_frobenius__neon(const float* a, const float* b, int n) {
  return error_frobenius_simd<VNeon>(a, b, n);
}
}  // namespace sdf_detail

}  // namespace hbeo::kernels
