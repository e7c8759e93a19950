// AVX2 vector traits, shared by every family's *__avx2.cpp: 8 float lanes.
// The files that include it are built with -mavx2 and never -mfma, so mul and
// add stay two roundings, as in the reference. Same interface and the same
// internal linkage as simd/sse2.h.
#pragma once
#if !defined(__AVX2__)
#error "simd/avx2.h belongs in *__avx2.cpp files (built with -mavx2)"
#endif
#include <immintrin.h>

#include <cstdint>

namespace hbeo::kernels {
namespace {

struct VAvx2 {
  using reg = __m256;
  static constexpr int kLanes = 8;
  static reg zero() { return _mm256_setzero_ps(); }
  static reg set1(float v) { return _mm256_set1_ps(v); }
  static reg iota() { return _mm256_setr_ps(0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f); }
  // load / store: p aligned to 32 bytes; loadu / storeu: any p.
  static reg load(const float* p) { return _mm256_load_ps(p); }
  static reg loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, reg v) { _mm256_store_ps(p, v); }
  static void storeu(float* p, reg v) { _mm256_storeu_ps(p, v); }
  // Eight int8 (8 bytes read) -> f32: vpmovsxbd + vcvtdq2ps, exact.
  static reg load_s8(const int8_t* p) {
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(b));
  }
  // All-ones lanes where the u8 at p (8 bytes read) is nonzero.
  static reg mask_nonzero_u8(const uint8_t* p) {
    const __m256i v = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
    const __m256i z = _mm256_setzero_si256();
    return _mm256_castsi256_ps(_mm256_xor_si256(_mm256_cmpeq_epi32(v, z), _mm256_set1_epi32(-1)));
  }
  static reg add(reg a, reg b) { return _mm256_add_ps(a, b); }
  static reg sub(reg a, reg b) { return _mm256_sub_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm256_mul_ps(a, b); }
  static reg min(reg a, reg b) { return _mm256_min_ps(a, b); }
  static reg sqrt(reg a) { return _mm256_sqrt_ps(a); }
  static reg neg(reg a) { return _mm256_xor_ps(a, _mm256_set1_ps(-0.0f)); }
  // vmaxps(a, 0) returns 0 unless a > 0: the reference's (a > 0 ? a : 0).
  static reg relu(reg a) { return _mm256_max_ps(a, _mm256_setzero_ps()); }
  // Masks: all-ones / all-zero lanes.
  static reg gt(reg a, reg b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
  static reg and_(reg m, reg a) { return _mm256_and_ps(m, a); }
  static reg andnot(reg m, reg a) { return _mm256_andnot_ps(m, a); }
  static reg select(reg m, reg a, reg b) { return _mm256_blendv_ps(b, a, m); }
  static reg first_lanes(int n) {
    const __m256i idx = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    return _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(n), idx));
  }
  static bool all_le(reg a, reg b) {
    return _mm256_movemask_ps(_mm256_cmp_ps(a, b, _CMP_LE_OQ)) == 0xFF;
  }
  static float hmax(reg v) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    m = _mm_max_ps(m, _mm_movehl_ps(m, m));
    m = _mm_max_ss(m, _mm_shuffle_ps(m, m, 1));
    return _mm_cvtss_f32(m);
  }
};

}  // namespace
}  // namespace hbeo::kernels
