// Diagonal Gaussian mixture over R^3, the MDN pose density (paper eq. 3 and
// the component form of eq. 5). Components are visited in index order and
// every sum has a fixed order, so results are the same bits on every build.
#include "hbeo/kernels/gmm.h"

#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/rng.h"

namespace hbeo::kernels {
namespace {

constexpr float kHalfLn2PiTimes3 = 2.75681559961401802f;  // (3/2) ln(2 pi)
constexpr float kMinVar = 1.17549435e-38f;                // smallest normal float
constexpr float kTwoPi = 6.28318548f;

inline bool valid_k(int k) { return k >= 1 && k <= kGmmMaxComponents; }

inline bool usable(const Gmm3& g, int i) {
  // !(v > 0) also rejects NaN: a component with no density takes no part.
  return g.weight[i] > 0.0f && g.var[i][0] > 0.0f && g.var[i][1] > 0.0f && g.var[i][2] > 0.0f;
}

// ln pi_i + ln N(x | mu_i, diag(var_i)) (paper eq. 5, one term).
inline float log_component(const Gmm3& g, int i, const float x[3]) {
  const float d0 = x[0] - g.mean[i][0];
  const float d1 = x[1] - g.mean[i][1];
  const float d2 = x[2] - g.mean[i][2];
  const float maha = (d0 * d0 / g.var[i][0] + d1 * d1 / g.var[i][1]) + d2 * d2 / g.var[i][2];
  const float logdet = (log_f32(g.var[i][0]) + log_f32(g.var[i][1])) + log_f32(g.var[i][2]);
  return ((log_f32(g.weight[i]) - 0.5f * maha) - 0.5f * logdet) - kHalfLn2PiTimes3;
}

// Box-Muller on two raw words, as rng_normal2 does it.
inline void normal_pair(uint32_t a, uint32_t b, float* z0, float* z1) {
  const float u1 = static_cast<float>((a >> 8) + 1u) * 0x1p-24f;  // (0, 1]
  const float u2 = rng_uniform01(b);
  const float r = sqrt_f32(-2.0f * log_f32(u1));
  float s, c;
  sincos_f32(kTwoPi * u2, &s, &c);
  *z0 = r * c;
  *z1 = r * s;
}

}  // namespace

float gmm3_log_density(const Gmm3& g, const float x[3]) {
  if (!valid_k(g.k)) return -__builtin_inff();
  float l[kGmmMaxComponents];
  bool any = false;
  float m = -__builtin_inff();
  int arg = -1;
  for (int i = 0; i < g.k; ++i) {
    if (!usable(g, i)) {
      l[i] = -__builtin_inff();
      continue;
    }
    l[i] = log_component(g, i, x);
    if (l[i] != l[i]) return l[i];  // NaN input stays NaN
    if (!any || l[i] > m) {
      m = l[i];
      arg = i;
    }
    any = true;
  }
  if (!any || m == -__builtin_inff()) return -__builtin_inff();
  // Stable log-sum-exp: ln sum exp(l_i) = m + log1p(sum_{i != arg} exp(l_i - m)).
  float rest = 0.0f;
  for (int i = 0; i < g.k; ++i) {
    if (i == arg || l[i] == -__builtin_inff()) continue;
    rest += exp_f32(l[i] - m);
  }
  return m + log1p_f32(rest);
}

int gmm3_pick(const Gmm3& g, float u) {
  if (!valid_k(g.k)) return 0;
  // Inverse CDF of the positive weights; scaling u by their sum makes slightly
  // unnormalised weights (rounding) pick every component with its share.
  float total = 0.0f;
  int last = -1;
  for (int i = 0; i < g.k; ++i) {
    if (g.weight[i] > 0.0f) {
      total += g.weight[i];
      last = i;
    }
  }
  if (last < 0) return 0;
  const float target = u * total;
  float c = 0.0f;
  for (int i = 0; i < g.k; ++i) {
    if (!(g.weight[i] > 0.0f)) continue;
    c += g.weight[i];
    if (target < c) return i;
  }
  return last;  // u*total rounded up to total
}

void gmm3_sample(const Gmm3& g, uint64_t seed, uint32_t stream, uint64_t index, float x[3]) {
  if (!valid_k(g.k)) {
    x[0] = x[1] = x[2] = 0.0f;
    return;
  }
  // Block 0 is rng_bits(seed, stream, index); block 1 is the same counter
  // with word 3 = 1, so one index owns eight words and no other index's.
  const Philox4 a = rng_bits(seed, stream, index);
  const Philox4 b =
      philox4x32_10(static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32), stream, 1u,
                    static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32));
  const int c = gmm3_pick(g, rng_uniform01(a.v[0]));
  float z[4];
  normal_pair(a.v[1], a.v[2], &z[0], &z[1]);
  normal_pair(b.v[0], b.v[1], &z[2], &z[3]);
  for (int d = 0; d < 3; ++d) x[d] = g.mean[c][d] + sqrt_f32(g.var[c][d]) * z[d];
}

void gmm3_from_logits(int k, const float* logits, const float* means, const float* var_pre,
                      float eps, Gmm3* out) {
  if (out == nullptr) return;
  if (!valid_k(k) || logits == nullptr || means == nullptr || var_pre == nullptr) {
    out->k = 0;  // unusable: gmm3_log_density returns -inf, sampling returns 0
    return;
  }
  out->k = k;
  // Softmax with the max subtracted (paper, pi_i = e^{z_i} / sum_j e^{z_j}).
  float m = logits[0];
  for (int i = 1; i < k; ++i) m = logits[i] > m ? logits[i] : m;
  if (m == -__builtin_inff() || m == __builtin_inff()) {
    // All -inf: nothing to prefer, uniform. Some +inf: those share the mass.
    int n = 0;
    for (int i = 0; i < k; ++i) n += (m == -__builtin_inff() || logits[i] == m) ? 1 : 0;
    for (int i = 0; i < k; ++i) {
      out->weight[i] =
          (m == -__builtin_inff() || logits[i] == m) ? 1.0f / static_cast<float>(n) : 0.0f;
    }
  } else {
    float sum = 0.0f;
    for (int i = 0; i < k; ++i) {
      out->weight[i] = exp_f32(logits[i] - m);
      sum += out->weight[i];
    }
    for (int i = 0; i < k; ++i) out->weight[i] = out->weight[i] / sum;
  }
  // Means and variances are component-major: entry 3*i + axis.
  for (int i = 0; i < k; ++i) {
    for (int d = 0; d < 3; ++d) {
      out->mean[i][d] = means[3 * i + d];
      const float z = var_pre[3 * i + d];
      // Translated ELU, continuous reading (DESIGN.md): ELU(z) + 1 + eps.
      float v = z > 0.0f ? (z + 1.0f) + eps : exp_f32(z) + eps;
      if (v < kMinVar) v = kMinVar;  // eps = 0 and z -> -inf must still give var > 0
      out->var[i][d] = v;
    }
  }
  for (int i = k; i < kGmmMaxComponents; ++i) {  // defined contents past k
    out->weight[i] = 0.0f;
    for (int d = 0; d < 3; ++d) {
      out->mean[i][d] = 0.0f;
      out->var[i][d] = 1.0f;
    }
  }
}

}  // namespace hbeo::kernels
