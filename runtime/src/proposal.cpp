// Proposals: where each anytime step's pose comes from (pipeline.h).
#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/rng.h"
#include "hbeo/kernels/so3.h"
#include "hbeo/pipeline.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;
using detail::refuse;

namespace {

constexpr float kNegInf = -__builtin_inff();
constexpr uint32_t kStreamMixture = 0;  // gmm3_sample stream
constexpr uint32_t kStreamUniform = 1;  // rng_uniform_quat stream

// ln h(|r|), h(t) = (1 - cos t) / t^2: the Haar measure of SO(3) in axis-angle
// coordinates, up to a constant; h -> 1/2 - t^2/24 as t -> 0.
float log_haar(const float r[3]) {
  const float t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  if (t2 < 1e-6f) return k::log_f32(0.5f - t2 / 24.0f);
  return k::log_f32((1.0f - k::cos_f32(k::sqrt_f32(t2))) / t2);
}

void copy3(const float* a, float r[3]) {
  for (int i = 0; i < 3; ++i) r[i] = a[i];
}

// Point estimates (one step).
void draw_regression(const ProposalContext& c, int, float r[3]) { copy3(c.point_r, r); }
void draw_top_mean(const ProposalContext& c, int, float r[3]) {
  copy3(c.density->pass[0].mean[c.order[0]], r);
}
// The 2K component means (the plain pass's by weight, then the mirrored
// pass's mapped back, by index): the one where the mixed density is
// highest; the earlier one on ties.
void draw_best_mean(const ProposalContext& c, int, float r[3]) {
  const PoseDensity& d = *c.density;
  const int K = d.pass[0].k;
  float best = kNegInf;
  for (int j = 0; j < 2 * K; ++j) {
    float rj[3];
    if (j < K)
      copy3(d.pass[0].mean[c.order[j]], rj);
    else
      k::so3_mirror_lateral(d.pass[1].mean[j - K], rj);
    const float v = log_density(d, rj);
    if (j == 0 || v > best) {
      best = v;
      copy3(rj, r);
    }
  }
}

// Anytime sources.
void draw_component_mean(const ProposalContext& c, int step, float r[3]) {
  copy3(c.density->pass[0].mean[c.order[step]], r);
}
void draw_mixture(const ProposalContext& c, int step, float r[3]) {
  k::gmm3_sample(c.density->pass[0], c.seed, kStreamMixture, static_cast<uint64_t>(step), r);
}
// Even steps sample the plain mixture, odd steps the mirrored one, mapped back.
void draw_mixture_or_mirror(const ProposalContext& c, int step, float r[3]) {
  if ((step & 1) == 0) return draw_mixture(c, step, r);
  float rm[3];
  k::gmm3_sample(c.density->pass[1], c.seed, kStreamMixture, static_cast<uint64_t>(step), rm);
  k::so3_mirror_lateral(rm, r);
}
void draw_uniform(const ProposalContext& c, int step, float r[3]) {
  float q[4], R[9];
  k::rng_uniform_quat(c.seed, kStreamUniform, static_cast<uint64_t>(step), q);
  k::quat_to_matrix(q, R);
  k::so3_log(R, r);
}

}  // namespace

float log_density(const PoseDensity& d, const float r[3]) {
  const float a = k::gmm3_log_density(d.pass[0], r);
  if (d.n_passes < 2) return a;
  float rm[3];
  k::so3_mirror_lateral(r, rm);
  // The mirrored pass's density, moved to r's coordinates: r -> rm keeps the
  // Haar measure, so its Jacobian is h(|r|) / h(|rm|).
  const float b = k::gmm3_log_density(d.pass[1], rm) + (log_haar(r) - log_haar(rm));
  // ln(exp(a) / 2 + exp(b) / 2), largest term first.
  const float hi = a > b ? a : b, lo = a > b ? b : a;
  if (hi == kNegInf) return kNegInf;
  return hi + k::log1p_f32(k::exp_f32(lo - hi)) - 0.693147182f;
}

Status compose_proposal(const Options& o, const ModelDesc& m, Proposal* p, const char** why) {
  const char* unused = nullptr;
  if (why == nullptr) why = &unused;
  *p = Proposal{};
  const bool mdn = m.head == HeadType::kMdn;
  switch (o.mode) {
    case Mode::kPointEstimate:
      if (o.mirror_tta && !mdn) return refuse(why, "init: mirror_tta needs an mdn-head model");
      p->source = !mdn ? draw_regression : o.mirror_tta ? draw_best_mean : draw_top_mean;
      p->name = !mdn ? "regression" : o.mirror_tta ? "best of both passes' means" : "top mean";
      return Status::kOk;
    case Mode::kUniformSdf:
      if (o.mirror_tta)
        return refuse(why, "init: mirror_tta needs the posterior, likelihood or point-estimate mode");
      p->source = draw_uniform;
      p->name = "uniform SO(3)";
      return Status::kOk;
    case Mode::kPosterior:
    case Mode::kLikelihood:
      if (!mdn) return refuse(why, "init: posterior and likelihood modes need an mdn-head model");
      p->source = o.mirror_tta ? draw_mixture_or_mirror : draw_mixture;
      p->name = o.mirror_tta ? "mixture, odd steps mirrored" : "mixture";
      if (o.means_first) {
        p->prefix = draw_component_mean;
        p->prefix_steps = m.mdn_k;
      }
      return Status::kOk;
  }
  return refuse(why, "init: unknown mode");
}

void propose(const Proposal& p, const ProposalContext& ctx, int step, float r[3]) {
  if (step < p.prefix_steps)
    p.prefix(ctx, step, r);
  else
    p.source(ctx, step, r);
}

}  // namespace hbeo
