// Diagonal Gaussian mixture over R^3: the MDN's pose density (paper eq. 3).
#pragma once
#include <cstdint>

namespace hbeo::kernels {

constexpr int kGmmMaxComponents = 8;

struct Gmm3 {
  int k = 0;                          // components in use, 1..kGmmMaxComponents
  float weight[kGmmMaxComponents];    // pi_i, sums to 1
  float mean[kGmmMaxComponents][3];
  float var[kGmmMaxComponents][3];    // diagonal variances, > 0
};

// ln p(x) = ln sum_i pi_i N(x | mu_i, diag(var_i)), stable log-sum-exp.
// Returns -inf if no component has positive weight.
float gmm3_log_density(const Gmm3& g, const float x[3]);

// Index of the component chosen by uniform u in [0,1) (inverse CDF of pi).
int gmm3_pick(const Gmm3& g, float u);

// One sample, a pure function of (seed, stream, index).
void gmm3_sample(const Gmm3& g, uint64_t seed, uint32_t stream, uint64_t index,
                 float x[3]);

// Builds a Gmm3 from raw network outputs (MDN head): weight = softmax(logits),
// var = ELU(z) + 1 + eps ("translated ELU", continuous reading, DESIGN.md).
// means and var_pre are component-major (entry 3*i + axis). Invalid k or a
// null pointer gives out->k = 0 (density -inf, samples 0).
void gmm3_from_logits(int k, const float* logits, const float* means,
                      const float* var_pre, float eps, Gmm3* out);

}  // namespace hbeo::kernels
