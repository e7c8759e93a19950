// SSE2 shape completion (complete_internal.h): the Gram's rank-n update in
// 4 x 8 register tiles; the reference's bits.
#include "complete_internal.h"
#include "complete_simd.h"
#include "simd/sse2.h"

namespace hbeo::kernels {

void complete_rank_update__sse2(int d, int n, const float* AW, const float* W,
                                const uint8_t* idx, float* A) {
  rank_update_simd<VSse2, 4, 2>(d, n, AW, W, idx, A);
}

}  // namespace hbeo::kernels
