// AVX-512F shape completion: the Gram's rank-n update in 4 x 32 register
// tiles (complete_simd.h over simd/avx512.h). Built with -mavx512f, never
// -mfma, add / sub / mul as separate roundings: the reference's bits. The
// block sums and the labels keep the AVX2 kernels (dispatch.cpp).
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's avx512fintrin.h passes _mm512_undefined_ps() as the masked
// builtins' unused source, which -Wmaybe-uninitialized reports once inlined
// here; nothing reads it (the mask is all ones).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "complete_internal.h"
#include "complete_simd.h"
#include "simd/avx512.h"

namespace hbeo::kernels {

void complete_rank_update__avx512(int d, int n, const float* AW, const float* W,
                                  const uint8_t* idx, float* A) {
  rank_update_simd<VAvx512, 4, 2>(d, n, AW, W, idx, A);
}

}  // namespace hbeo::kernels
