// AVX2 shape decode: 8 voxels per vector (vpmovsxbd + vcvtdq2ps, exact),
// 8 vectors = one 64-byte basis line per j.
#include <immintrin.h>

#include "decode_tile.h"
#include "hbeo/kernels/decode.h"

namespace hbeo::kernels {
namespace {

struct VAvx2 {
  using reg = __m256;
  static constexpr int W = 8;
  static reg zero() { return _mm256_setzero_ps(); }
  static reg set1(float v) { return _mm256_set1_ps(v); }
  static reg load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, reg v) { _mm256_storeu_ps(p, v); }
  static reg add(reg a, reg b) { return _mm256_add_ps(a, b); }
  static reg mul(reg a, reg b) { return _mm256_mul_ps(a, b); }
  static reg load_s8(const int8_t* p) {
    const __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
    return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(b));
  }
};

}  // namespace

void decode_s8_f32__avx2(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out) {
  decode_simd<VAvx2, 8>(d, n_vox, basis, scale, mean, coeff, out);
}

}  // namespace hbeo::kernels
