// SSE2 vector traits, shared by every family's *__sse2.cpp (nn_tile.h,
// decode_tile.h, sdf_simd_impl.h are written over this interface): 4 float
// lanes. Each operation is one IEEE-exact instruction (or a sequence that is
// exact), so a template over these traits keeps the reference's bits as long
// as it keeps the reference's order of operations.
//
// Internal linkage on purpose: a copy compiled with other flags (an AVX2
// file) can never be merged with this one by the linker.
#pragma once
#if !defined(__SSE2__)
#error "simd/sse2.h belongs in *__sse2.cpp files (x86-64 builds)"
#endif
#include <emmintrin.h>

#include <cstdint>
#include <cstring>

namespace hbeo::kernels {
namespace {

struct VSse2 {
  using reg = __m128;
  static constexpr int kLanes = 4;
  static reg zero() { return _mm_setzero_ps(); }
  static reg set1(float v) { return _mm_set1_ps(v); }
  static reg iota() { return _mm_setr_ps(0.f, 1.f, 2.f, 3.f); }
  // load / store: p aligned to 16 bytes; loadu / storeu: any p.
  static reg load(const float* p) { return _mm_load_ps(p); }
  static reg loadu(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, reg v) { _mm_store_ps(p, v); }
  static void storeu(float* p, reg v) { _mm_storeu_ps(p, v); }
  // Four int8 (exactly 4 bytes read) -> f32 by unpack + arithmetic shift:
  // SSE2 has no pmovsx. Exact.
  static reg load_s8(const int8_t* p) {
    int32_t raw;
    std::memcpy(&raw, p, 4);
    __m128i b = _mm_cvtsi32_si128(raw);
    b = _mm_unpacklo_epi8(b, b);                       // byte in high half
    b = _mm_srai_epi32(_mm_unpacklo_epi16(b, b), 24);  // sign-extend
    return _mm_cvtepi32_ps(b);
  }
  // All-ones lanes where the u8 at p (4 bytes read) is nonzero.
  static reg mask_nonzero_u8(const uint8_t* p) {
    int32_t word;
    std::memcpy(&word, p, 4);
    const __m128i z = _mm_setzero_si128();
    __m128i v = _mm_unpacklo_epi8(_mm_cvtsi32_si128(word), z);
    v = _mm_unpacklo_epi16(v, z);
    return _mm_castsi128_ps(_mm_xor_si128(_mm_cmpeq_epi32(v, z), _mm_set1_epi32(-1)));
  }
  static reg add(reg a, reg b) { return _mm_add_ps(a, b); }
  static reg sub(reg a, reg b) { return _mm_sub_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm_mul_ps(a, b); }
  static reg min(reg a, reg b) { return _mm_min_ps(a, b); }
  static reg sqrt(reg a) { return _mm_sqrt_ps(a); }
  static reg neg(reg a) { return _mm_xor_ps(a, _mm_set1_ps(-0.0f)); }
  // maxps(a, 0) returns 0 unless a > 0: the reference's (a > 0 ? a : 0).
  static reg relu(reg a) { return _mm_max_ps(a, _mm_setzero_ps()); }
  // Masks: all-ones / all-zero lanes.
  static reg gt(reg a, reg b) { return _mm_cmpgt_ps(a, b); }
  static reg and_(reg m, reg a) { return _mm_and_ps(m, a); }
  static reg andnot(reg m, reg a) { return _mm_andnot_ps(m, a); }
  static reg select(reg m, reg a, reg b) {
    return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b));
  }
  static reg first_lanes(int n) {
    const __m128i idx = _mm_setr_epi32(0, 1, 2, 3);
    return _mm_castsi128_ps(_mm_cmplt_epi32(idx, _mm_set1_epi32(n)));
  }
  static bool all_le(reg a, reg b) { return _mm_movemask_ps(_mm_cmple_ps(a, b)) == 0xF; }
  static float hmax(reg v) {
    v = _mm_max_ps(v, _mm_movehl_ps(v, v));
    v = _mm_max_ss(v, _mm_shuffle_ps(v, v, 1));
    return _mm_cvtss_f32(v);
  }
};

}  // namespace
}  // namespace hbeo::kernels
