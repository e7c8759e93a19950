// Counter-based RNG (skeleton).
#include "hbeo/kernels/rng.h"

namespace hbeo::kernels {

Philox4 philox4x32_10(uint32_t, uint32_t, uint32_t, uint32_t, uint32_t, uint32_t) {
  return Philox4{{0, 0, 0, 0}};
}
Philox4 rng_bits(uint64_t, uint32_t, uint64_t) { return Philox4{{0, 0, 0, 0}}; }
float rng_uniform01(uint32_t w) { return static_cast<float>(w >> 8) * (1.0f / 16777216.0f); }
void rng_normal2(uint64_t, uint32_t, uint64_t, float out[2]) { out[0] = out[1] = 0.0f; }
void rng_uniform_quat(uint64_t, uint32_t, uint64_t, float q[4]) {
  q[0] = 1.0f; q[1] = q[2] = q[3] = 0.0f;
}

}  // namespace hbeo::kernels
