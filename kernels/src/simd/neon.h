// NEON (aarch64) vector traits, shared by every family's *__neon.cpp: 4 float
// lanes. vmulq + vaddq, never vfmaq / vmlaq: a fused multiply-add rounds once
// and would differ from the reference. Same interface and the same internal
// linkage as simd/sse2.h.
#pragma once
#if !defined(__ARM_NEON)
#error "simd/neon.h belongs in *__neon.cpp files (aarch64 builds)"
#endif
#include <arm_neon.h>

#include <cstdint>
#include <cstring>

namespace hbeo::kernels {
namespace {

struct VNeon {
  using reg = float32x4_t;
  static constexpr int kLanes = 4;
  static uint32x4_t u(reg v) { return vreinterpretq_u32_f32(v); }
  static reg f(uint32x4_t v) { return vreinterpretq_f32_u32(v); }
  static reg zero() { return vdupq_n_f32(0.0f); }
  static reg set1(float v) { return vdupq_n_f32(v); }
  static reg iota() {
    static const float k[4] = {0.f, 1.f, 2.f, 3.f};
    return vld1q_f32(k);
  }
  // NEON loads have no alignment form: load and loadu are the same.
  static reg load(const float* p) { return vld1q_f32(p); }
  static reg loadu(const float* p) { return vld1q_f32(p); }
  static void store(float* p, reg v) { vst1q_f32(p, v); }
  static void storeu(float* p, reg v) { vst1q_f32(p, v); }
  // Four int8 (exactly 4 bytes read) -> f32 by two widenings, exact.
  static reg load_s8(const int8_t* p) {
    int32_t raw;
    std::memcpy(&raw, p, 4);
    const int8x8_t b = vreinterpret_s8_s32(vdup_n_s32(raw));
    const int16x4_t h = vget_low_s16(vmovl_s8(b));
    return vcvtq_f32_s32(vmovl_s16(h));
  }
  // All-ones lanes where the u8 at p (4 bytes read) is nonzero.
  static reg mask_nonzero_u8(const uint8_t* p) {
    uint32_t word;
    std::memcpy(&word, p, 4);
    const uint8x8_t b = vreinterpret_u8_u32(vdup_n_u32(word));
    const uint32x4_t v = vmovl_u16(vget_low_u16(vmovl_u8(b)));
    return f(vtstq_u32(v, v));
  }
  static reg add(reg a, reg b) { return vaddq_f32(a, b); }
  static reg sub(reg a, reg b) { return vsubq_f32(a, b); }
  static reg mul(reg a, reg b) { return vmulq_f32(a, b); }
  static reg min(reg a, reg b) { return vminq_f32(a, b); }
  static reg sqrt(reg a) { return vsqrtq_f32(a); }
  static reg neg(reg a) { return vnegq_f32(a); }
  // vmaxq propagates NaN; select keeps the reference's (a > 0 ? a : 0).
  static reg relu(reg a) {
    const reg z = vdupq_n_f32(0.0f);
    return vbslq_f32(vcgtq_f32(a, z), a, z);
  }
  // Masks: all-ones / all-zero lanes.
  static reg gt(reg a, reg b) { return f(vcgtq_f32(a, b)); }
  static reg and_(reg m, reg a) { return f(vandq_u32(u(m), u(a))); }
  static reg andnot(reg m, reg a) { return f(vbicq_u32(u(a), u(m))); }
  static reg select(reg m, reg a, reg b) { return vbslq_f32(u(m), a, b); }
  static reg first_lanes(int n) {
    static const int32_t k[4] = {0, 1, 2, 3};
    return f(vcltq_s32(vld1q_s32(k), vdupq_n_s32(n)));
  }
  static bool all_le(reg a, reg b) { return vminvq_u32(vcleq_f32(a, b)) != 0; }
  static float hmax(reg v) { return vmaxvq_f32(v); }
};

}  // namespace
}  // namespace hbeo::kernels
