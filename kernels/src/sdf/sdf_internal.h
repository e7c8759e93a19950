// Shared by the SDF reference and its SIMD variants: argument checks, scratch
// layout and the Frobenius variants' declarations. Not a public header.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/sdf.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace hbeo::kernels::sdf_detail {

// Widest vector (AVX2: 8 floats); SIMD planes use this padded row stride so
// every block load stays inside the plane.
constexpr int kPadLanes = 8;
constexpr std::size_t kAlign = 64;

inline int padded_stride(int w) { return (w + kPadLanes - 1) / kPadLanes * kPadLanes; }

// Two planes (w padded x h, 4 bytes each) plus three row buffers for the
// reference's lower envelope, plus slack for aligning the caller's pointer.
inline std::size_t scratch_bytes(int w, int h) {
  const std::size_t plane = std::size_t(padded_stride(w)) * std::size_t(h) * 4u;
  return 2u * plane + 3u * std::size_t(kSdfMaxDim) * 4u + kAlign;
}

// Rounds scratch up to kAlign; the slack in scratch_bytes pays for it.
inline uint8_t* align_scratch(void* scratch) {
  const std::uintptr_t p = reinterpret_cast<std::uintptr_t>(scratch);
  return reinterpret_cast<uint8_t*>((p + (kAlign - 1)) & ~std::uintptr_t(kAlign - 1));
}

// Argument checks common to every transform, in one order so that every
// variant returns the same code for the same bad input.
inline Status check_args(const uint8_t* mask, int w, int h, const void* out,
                         const void* scratch, std::size_t scratch_len) {
  if (mask == nullptr || out == nullptr || w <= 0 || h <= 0) return Status::kInvalidArgument;
  if (w > kSdfMaxDim || h > kSdfMaxDim) return Status::kSizeTooLarge;
  if (scratch == nullptr || scratch_len < scratch_bytes(w, h)) return Status::kScratchTooSmall;
  return Status::kOk;
}

// kEmptyMask / kDegenerateMask of the signed field, from the object count.
inline Status check_mask_sides(const uint8_t* mask, int w, int h) {
  const int n = w * h;
  int objects = 0;
  for (int i = 0; i < n; ++i) objects += mask[i] != 0 ? 1 : 0;
  if (objects == 0) return Status::kEmptyMask;
  if (objects == n) return Status::kDegenerateMask;
  return Status::kOk;
}

// IEEE sqrt through the instruction itself: -fno-fast-math after
// -fno-math-errno turns errno back on, and __builtin_sqrtf then keeps a call
// to libm's sqrtf for negative inputs. Same correctly rounded result.
inline float sqrt_ieee(float x) {
#if defined(__SSE2__)
  return _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(x)));
#elif defined(__aarch64__)
  return vget_lane_f32(vsqrt_f32(vdup_n_f32(x)), 0);
#else
  return __builtin_sqrtf(x);
#endif
}

// Combination order of the 8 partial sums of sdf_error_frobenius.
inline float combine8(const float* s) {
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

// Returned by sdf_error_frobenius for a null pointer or n < 0 (a norm is >= 0).
constexpr float kFrobeniusBadArg = -1.0f;

// Variants of sdf_error_frobenius; only this architecture's are built.
float error_frobenius_ref(const float* a, const float* b, int n);
#if defined(HBEO_ARCH_X86)
float error_frobenius__sse2(const float* a, const float* b, int n);
float error_frobenius__avx2(const float* a, const float* b, int n);
#endif
#if defined(HBEO_ARCH_ARM)
float error_frobenius__neon(const float* a, const float* b, int n);
#endif

}  // namespace hbeo::kernels::sdf_detail
