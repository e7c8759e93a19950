// SSE2 shape decode: 4 voxels per vector (int8 -> f32 by unpack + shift),
// 8 vectors per block.
#include "decode_tile.h"
#include "hbeo/kernels/decode.h"
#include "simd/sse2.h"

namespace hbeo::kernels {

void decode_s8_f32__sse2(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out) {
  decode_simd<VSse2, 8>(d, n_vox, basis, scale, mean, coeff, out);
}

}  // namespace hbeo::kernels
