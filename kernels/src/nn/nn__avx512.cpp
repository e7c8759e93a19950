// AVX-512F conv2d (no FMA: compiled with -mavx512f, add and mul as separate
// roundings, simd/avx512.h): 16 lanes across output channels, 6 pixels x 32
// channels per tile, the AVX2 tile's loop order and the reference's sums.
// The fully connected layers keep the AVX2 kernel (dispatch.cpp).
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's avx512fintrin.h passes _mm512_undefined_ps() as the masked
// builtins' unused source, which -Wmaybe-uninitialized reports once inlined
// here; nothing reads it (the mask is all ones).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "nn_tile.h"
#include "simd/avx512.h"

namespace hbeo::kernels {

void conv2d_f32__avx512(const Conv2dShape& s, const float* in, const float* w,
                        const float* bias, Act act, float* out) {
  conv2d_simd<VAvx512, 6, 2>(s, in, w, bias, act, out);
}

}  // namespace hbeo::kernels
