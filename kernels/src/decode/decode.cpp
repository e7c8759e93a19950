// Reference shape decode (paper eq. 2); decode_s8_f32 picks a variant in
// ../dispatch.cpp.
#include "hbeo/kernels/decode.h"

#include "decode_tile.h"

namespace hbeo::kernels {

void decode_s8_f32_ref(int d, int n_vox, const int8_t* basis,
                       const float* scale, const float* mean,
                       const float* coeff, float* out) {
  if (!decode_args_ok(d, n_vox, basis, scale, coeff, out)) return;
  for (int v = 0; v < n_vox; ++v) {
    float acc = mean != nullptr ? mean[v] : 0.0f;
    for (int j = 0; j < d; ++j) {
      const float c = scale[j] * coeff[j];  // c_j first, as decode.h fixes
      acc = acc + static_cast<float>(basis[static_cast<ptrdiff_t>(j) * n_vox + v]) * c;
    }
    out[v] = acc;
  }
}

}  // namespace hbeo::kernels
