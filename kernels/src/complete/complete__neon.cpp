// NEON shape completion (complete_internal.h): the Gram's rank-n update in
// 4 x 16 register tiles (vmulq + vsubq, never fused); the reference's bits.
#include "complete_internal.h"
#include "complete_simd.h"
#include "simd/neon.h"

namespace hbeo::kernels {

void complete_rank_update__neon(int d, int n, const float* AW, const float* W,
                                const uint8_t* idx, float* A) {
  rank_update_simd<VNeon, 4, 4>(d, n, AW, W, idx, A);
}

}  // namespace hbeo::kernels
