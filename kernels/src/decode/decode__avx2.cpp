// AVX2 shape decode: 8 voxels per vector (vpmovsxbd + vcvtdq2ps, exact),
// 8 vectors = one 64-byte basis line per j.
#include "decode_tile.h"
#include "hbeo/kernels/decode.h"
#include "simd/avx2.h"

namespace hbeo::kernels {

void decode_s8_f32__avx2(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out) {
  decode_simd<VAvx2, 8>(d, n_vox, basis, scale, mean, coeff, out);
}

}  // namespace hbeo::kernels
