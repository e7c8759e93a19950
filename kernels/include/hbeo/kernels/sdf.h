// Exact 2-D Euclidean distance transform and signed distance field of a mask.
//
// Sign convention: sdf(p) = d_out(p) - d_in(p), where d_out(p) is the distance
// from pixel centre p to the nearest object pixel centre (0 on the object) and
// d_in(p) the distance to the nearest background pixel centre (0 on the
// background). Positive outside, negative inside; |sdf| >= 1 everywhere.
// Distances are sqrt of exact integer squared distances (IEEE sqrt: exact
// rounding, identical on every build).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/status.h"

namespace hbeo::kernels {

constexpr int kSdfMaxDim = 256;  // width and height bound

// Scratch bytes the transforms below need for a w x h image (any alignment;
// 0 when w or h is outside 1..kSdfMaxDim). About 8*w*h + 3 KiB.
std::size_t sdf_scratch_bytes(int w, int h);

// out_sq[y*w+x] = squared distance to the nearest pixel with
// (mask != 0) == (target != 0); kInfSq where there is none.
constexpr int32_t kEdtInfSq = INT32_MAX;
Status edt_sq_u8(const uint8_t* mask, int w, int h, uint8_t target,
                 int32_t* out_sq, void* scratch, std::size_t scratch_bytes);

// Signed field as above. kEmptyMask if no object pixel, kDegenerateMask if no
// background pixel.
Status sdf_f32_u8(const uint8_t* mask, int w, int h, float* out, void* scratch,
                  std::size_t scratch_bytes);

// e_R of the paper's eq. 7 (eq:depth_error): Frobenius norm of (a - b) over n values.
// Fixed summation order, the same in every variant: partial sum j (0..7)
// accumulates (a[i]-b[i])^2 for i = j mod 8 in increasing i, combined as
// ((s0+s1)+(s2+s3))+((s4+s5)+(s6+s7)), then IEEE sqrt. Returns -1 for a null
// pointer or n < 0, 0 for n == 0.
float sdf_error_frobenius(const float* a, const float* b, int n);

// Variants, for tests and benchmarks (sdf_f32_u8 picks one, isa.h). Only
// this architecture's are declared: the others are not in the library.
Status sdf_f32_u8_ref(const uint8_t*, int, int, float*, void*, std::size_t);
#if defined(HBEO_ARCH_X86)
Status sdf_f32_u8__sse2(const uint8_t*, int, int, float*, void*, std::size_t);
Status sdf_f32_u8__avx2(const uint8_t*, int, int, float*, void*, std::size_t);
#endif
#if defined(HBEO_ARCH_ARM)
Status sdf_f32_u8__neon(const uint8_t*, int, int, float*, void*, std::size_t);
#endif

}  // namespace hbeo::kernels
