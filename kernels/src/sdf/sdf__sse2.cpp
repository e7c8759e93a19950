// SSE2 variant of the signed field and the Frobenius error (sdf_simd_impl.h).
#include "sdf_simd_impl.h"
#include "simd/sse2.h"

namespace hbeo::kernels {

Status sdf_f32_u8__sse2(const uint8_t* mask, int w, int h, float* out, void* scratch,
                        std::size_t scratch_bytes) {
  return sdf_detail::sdf_simd<VSse2>(mask, w, h, out, scratch, scratch_bytes);
}

namespace sdf_detail {
float error_frobenius__sse2(const float* a, const float* b, int n) {
  return error_frobenius_simd<VSse2>(a, b, n);
}
}  // namespace sdf_detail

}  // namespace hbeo::kernels
