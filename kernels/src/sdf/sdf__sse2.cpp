// SSE2 variant of the signed field and the Frobenius error (sdf_simd_impl.h).
#include <emmintrin.h>

#include "sdf_simd_impl.h"

namespace hbeo::kernels {
namespace {

struct VSse2 {
  using T = __m128;
  static constexpr int kLanes = 4;
  static T set1(float v) { return _mm_set1_ps(v); }
  static T load(const float* p) { return _mm_load_ps(p); }
  static T loadu(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, T v) { _mm_store_ps(p, v); }
  static void storeu(float* p, T v) { _mm_storeu_ps(p, v); }
  static T add(T a, T b) { return _mm_add_ps(a, b); }
  static T sub(T a, T b) { return _mm_sub_ps(a, b); }
  static T mul(T a, T b) { return _mm_mul_ps(a, b); }
  static T min(T a, T b) { return _mm_min_ps(a, b); }
  static T sqrt(T a) { return _mm_sqrt_ps(a); }
  static T neg(T a) { return _mm_xor_ps(a, _mm_set1_ps(-0.0f)); }
  static T gt(T a, T b) { return _mm_cmpgt_ps(a, b); }
  static T and_(T m, T a) { return _mm_and_ps(m, a); }
  static T andnot(T m, T a) { return _mm_andnot_ps(m, a); }
  static T select(T m, T a, T b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); }
  static T iota() { return _mm_setr_ps(0.f, 1.f, 2.f, 3.f); }
  static T first_lanes(int n) {
    const __m128i idx = _mm_setr_epi32(0, 1, 2, 3);
    return _mm_castsi128_ps(_mm_cmplt_epi32(idx, _mm_set1_epi32(n)));
  }
  static T mask_nonzero_u8(const uint8_t* p) {
    int32_t word;
    std::memcpy(&word, p, 4);
    const __m128i z = _mm_setzero_si128();
    __m128i v = _mm_unpacklo_epi8(_mm_cvtsi32_si128(word), z);
    v = _mm_unpacklo_epi16(v, z);
    return _mm_castsi128_ps(_mm_xor_si128(_mm_cmpeq_epi32(v, z), _mm_set1_epi32(-1)));
  }
  static bool all_le(T a, T b) { return _mm_movemask_ps(_mm_cmple_ps(a, b)) == 0xF; }
  static float hmax(T v) {
    v = _mm_max_ps(v, _mm_movehl_ps(v, v));
    v = _mm_max_ss(v, _mm_shuffle_ps(v, v, 1));
    return _mm_cvtss_f32(v);
  }
};

}  // namespace

Status sdf_f32_u8__sse2(const uint8_t* mask, int w, int h, float* out, void* scratch,
                        std::size_t scratch_bytes) {
  return sdf_detail::sdf_simd<VSse2>(mask, w, h, out, scratch, scratch_bytes);
}

namespace sdf_detail {
float error_frobenius__sse2(const float* a, const float* b, int n) {
  return error_frobenius_simd<VSse2>(a, b, n);
}
}  // namespace sdf_detail

}  // namespace hbeo::kernels
