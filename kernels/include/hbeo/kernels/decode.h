// Shape decode (paper eq. 2): o_hat = W o' (+ mean, optional), the basis
// stored as int8 with one f32 scale per basis vector (the largest constant of
// the model: 32^3 x 64 int8 = 2 MiB instead of 8 MiB f32).
//
// out[v] = mean[v] + sum_j basis[j * n_vox + v] * (scale[j] * coeff[j]),
// j ascending, c_j = scale[j] * coeff[j] computed first, separate mul/add.
// mean may be null (then the sum starts from 0).
#pragma once
#include <cstdint>

namespace hbeo::kernels {

void decode_s8_f32(int d, int n_vox, const int8_t* basis, const float* scale,
                   const float* mean, const float* coeff, float* out);
// Variants, for tests and benchmarks (decode_s8_f32 picks one, isa.h). Only
// this architecture's are declared: the others are not in the library.
void decode_s8_f32_ref(int d, int n_vox, const int8_t* basis,
                       const float* scale, const float* mean,
                       const float* coeff, float* out);
#if defined(HBEO_ARCH_X86)
void decode_s8_f32__sse2(int, int, const int8_t*, const float*, const float*,
                         const float*, float*);
void decode_s8_f32__avx2(int, int, const int8_t*, const float*, const float*,
                         const float*, float*);
#endif
#if defined(HBEO_ARCH_ARM)
void decode_s8_f32__neon(int, int, const int8_t*, const float*, const float*,
                         const float*, float*);
#endif

}  // namespace hbeo::kernels
