// NEON variant of the signed field and the Frobenius error (sdf_simd_impl.h).
#include "sdf_simd_impl.h"
#include "simd/neon.h"

namespace hbeo::kernels {

Status sdf_f32_u8__neon(const uint8_t* mask, int w, int h, float* out, void* scratch,
                        std::size_t scratch_bytes) {
  return sdf_detail::sdf_simd<VNeon>(mask, w, h, out, scratch, scratch_bytes);
}

namespace sdf_detail {
float error_frobenius__neon(const float* a, const float* b, int n) {
  return error_frobenius_simd<VNeon>(a, b, n);
}
}  // namespace sdf_detail

}  // namespace hbeo::kernels
