// Reference shape decode (paper eq. 2) and its dispatch point.
#include "hbeo/kernels/decode.h"

#include "decode_tile.h"
#include "hbeo/kernels/isa.h"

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

void decode_s8_f32(int d, int n_vox, const int8_t* basis, const float* scale,
                   const float* mean, const float* coeff, float* out) {
  switch (isa_active()) {
#if defined(HBEO_ARCH_X86)
    case Isa::kAvx2: decode_s8_f32__avx2(d, n_vox, basis, scale, mean, coeff, out); return;
    case Isa::kSse2: decode_s8_f32__sse2(d, n_vox, basis, scale, mean, coeff, out); return;
#endif
#if defined(HBEO_ARCH_ARM)
    case Isa::kNeon: decode_s8_f32__neon(d, n_vox, basis, scale, mean, coeff, out); return;
#endif
    default: decode_s8_f32_ref(d, n_vox, basis, scale, mean, coeff, out); return;
  }
}

}  // namespace hbeo::kernels
