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

// Scratch bytes the transforms below need for a w x h image.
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

// e_R of the paper's eq. 5: Frobenius norm of (a - b) over n values.
// Fixed summation order (8 interleaved partial sums, combined pairwise), the
// same in every variant.
float sdf_error_frobenius(const float* a, const float* b, int n);

// Variants, for tests and benchmarks (dispatch picks one).
Status sdf_f32_u8_ref(const uint8_t*, int, int, float*, void*, std::size_t);
Status sdf_f32_u8__sse2(const uint8_t*, int, int, float*, void*, std::size_t);
Status sdf_f32_u8__avx2(const uint8_t*, int, int, float*, void*, std::size_t);
Status sdf_f32_u8__neon(const uint8_t*, int, int, float*, void*, std::size_t);

}  // namespace hbeo::kernels
