// AVX2 variant of the signed field and the Frobenius error (sdf_simd_impl.h).
// Built with -mavx2 only (no -mfma), so mul and add stay separate.
#include <immintrin.h>

#include "sdf_simd_impl.h"

namespace hbeo::kernels {
namespace {

struct VAvx2 {
  using T = __m256;
  static constexpr int kLanes = 8;
  static T set1(float v) { return _mm256_set1_ps(v); }
  static T load(const float* p) { return _mm256_load_ps(p); }
  static T loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, T v) { _mm256_store_ps(p, v); }
  static void storeu(float* p, T v) { _mm256_storeu_ps(p, v); }
  static T add(T a, T b) { return _mm256_add_ps(a, b); }
  static T sub(T a, T b) { return _mm256_sub_ps(a, b); }
  static T mul(T a, T b) { return _mm256_mul_ps(a, b); }
  static T min(T a, T b) { return _mm256_min_ps(a, b); }
  static T sqrt(T a) { return _mm256_sqrt_ps(a); }
  static T neg(T a) { return _mm256_xor_ps(a, _mm256_set1_ps(-0.0f)); }
  static T gt(T a, T b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
  static T and_(T m, T a) { return _mm256_and_ps(m, a); }
  static T andnot(T m, T a) { return _mm256_andnot_ps(m, a); }
  static T select(T m, T a, T b) { return _mm256_blendv_ps(b, a, m); }
  static T iota() { return _mm256_setr_ps(0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f); }
  static T first_lanes(int n) {
    const __m256i idx = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    return _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(n), idx));
  }
  static T mask_nonzero_u8(const uint8_t* p) {
    const __m256i v = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
    const __m256i z = _mm256_setzero_si256();
    return _mm256_castsi256_ps(_mm256_xor_si256(_mm256_cmpeq_epi32(v, z), _mm256_set1_epi32(-1)));
  }
  static bool all_le(T a, T b) {
    return _mm256_movemask_ps(_mm256_cmp_ps(a, b, _CMP_LE_OQ)) == 0xFF;
  }
  static float hmax(T v) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    m = _mm_max_ps(m, _mm_movehl_ps(m, m));
    m = _mm_max_ss(m, _mm_shuffle_ps(m, m, 1));
    return _mm_cvtss_f32(m);
  }
};

}  // namespace

Status sdf_f32_u8__avx2(const uint8_t* mask, int w, int h, float* out, void* scratch,
                        std::size_t scratch_bytes) {
  return sdf_detail::sdf_simd<VAvx2>(mask, w, h, out, scratch, scratch_bytes);
}

namespace sdf_detail {
float error_frobenius__avx2(const float* a, const float* b, int n) {
  return error_frobenius_simd<VAvx2>(a, b, n);
}
}  // namespace sdf_detail

}  // namespace hbeo::kernels
