// Diagonal Gaussian mixture (skeleton).
#include "hbeo/kernels/gmm.h"

namespace hbeo::kernels {

float gmm3_log_density(const Gmm3&, const float[3]) { return 0.0f; }
int gmm3_pick(const Gmm3&, float) { return 0; }
void gmm3_sample(const Gmm3&, uint64_t, uint32_t, uint64_t, float x[3]) { x[0] = x[1] = x[2] = 0.0f; }
void gmm3_from_logits(int k, const float*, const float*, const float*, float, Gmm3* out) { out->k = k; }

}  // namespace hbeo::kernels
