// SSE2 shape decode: int8 -> f32 by unpack + arithmetic shift (SSE2 has no
// pmovsx), 4 voxels per vector, 8 vectors per block.
#include <emmintrin.h>

#include <cstring>

#include "decode_tile.h"
#include "hbeo/kernels/decode.h"

namespace hbeo::kernels {
namespace {

struct VSse2 {
  using reg = __m128;
  static constexpr int W = 4;
  static reg zero() { return _mm_setzero_ps(); }
  static reg set1(float v) { return _mm_set1_ps(v); }
  static reg load(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, reg v) { _mm_storeu_ps(p, v); }
  static reg add(reg a, reg b) { return _mm_add_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm_mul_ps(a, b); }
  static reg load_s8(const int8_t* p) {
    int32_t raw;
    std::memcpy(&raw, p, 4);  // exactly 4 bytes: never reads past the row
    __m128i b = _mm_cvtsi32_si128(raw);
    b = _mm_unpacklo_epi8(b, b);                            // byte in high half
    b = _mm_srai_epi32(_mm_unpacklo_epi16(b, b), 24);       // sign-extend
    return _mm_cvtepi32_ps(b);
  }
};

}  // namespace

void decode_s8_f32__sse2(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out) {
  decode_simd<VSse2, 8>(d, n_vox, basis, scale, mean, coeff, out);
}

}  // namespace hbeo::kernels
