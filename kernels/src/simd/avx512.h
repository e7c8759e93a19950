// AVX-512F vector traits: 16 float lanes, for the families whose kernels
// gain from the width (the convolution and the completion's rank update).
// The files that include it are built with -mavx512f and never -mfma;
// AVX-512F has its own FMA forms, so
// add and mul go through the *_round_ps builtins with the current rounding
// mode: plain vaddps / vmulps that no compiler flag can contract into an FMA
// (the library is built with -ffp-contract=off as well). Same interface and
// internal linkage as simd/avx2.h, for the operations its users need.
#pragma once
#if !defined(__AVX512F__)
#error "simd/avx512.h belongs in *__avx512.cpp files (built with -mavx512f)"
#endif
#include <immintrin.h>

namespace hbeo::kernels {
namespace {

struct VAvx512 {
  using reg = __m512;
  static constexpr int kLanes = 16;
  static reg zero() { return _mm512_setzero_ps(); }
  static reg set1(float v) { return _mm512_set1_ps(v); }
  static reg loadu(const float* p) { return _mm512_loadu_ps(p); }
  static void storeu(float* p, reg v) { _mm512_storeu_ps(p, v); }
  static reg add(reg a, reg b) { return _mm512_add_round_ps(a, b, _MM_FROUND_CUR_DIRECTION); }
  static reg mul(reg a, reg b) { return _mm512_mul_round_ps(a, b, _MM_FROUND_CUR_DIRECTION); }
  static reg sub(reg a, reg b) { return _mm512_sub_round_ps(a, b, _MM_FROUND_CUR_DIRECTION); }
  // vmaxps(a, 0) returns 0 unless a > 0: the reference's (a > 0 ? a : 0).
  static reg relu(reg a) { return _mm512_max_ps(a, _mm512_setzero_ps()); }
  static reg iota() {
    return _mm512_setr_ps(0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f, 8.f, 9.f, 10.f, 11.f, 12.f,
                          13.f, 14.f, 15.f);
  }
  // Masks as all-ones / all-zero lanes, as the narrower traits hold them
  // (AVX-512F compares give a k-register; these convert to and from it).
  static reg gt(reg a, reg b) {
    const __mmask16 k = _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ);
    return _mm512_castsi512_ps(_mm512_maskz_mov_epi32(k, _mm512_set1_epi32(-1)));
  }
  static reg select(reg m, reg a, reg b) {
    const __mmask16 k = _mm512_test_epi32_mask(_mm512_castps_si512(m), _mm512_castps_si512(m));
    return _mm512_mask_blend_ps(k, b, a);
  }
};

}  // namespace
}  // namespace hbeo::kernels
