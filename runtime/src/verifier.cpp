// Verifier terms: how a rendered candidate is scored against the input crop
// (pipeline.h). Each term adds its score to the candidate's ln posterior.
#include <cstring>

#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/depth.h"
#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/sdf.h"
#include "hbeo/pipeline.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;

using detail::finite;
using detail::refuse;

namespace {

// Paper eqs. 7-8: e_R = ||SDF(D) - SDF(D_R)||_F at the crop size; ln prior =
// -w ln(e_R^4 + eps) (w = 1 is the paper's eq. 10; 1 multiplies by one, the
// same bits as without it). weight = w, param = eps.
void silhouette_prior(const ScoreTerm& t, const ScoreInput& in, Candidate* c) {
  const float e = k::sdf_error_frobenius(in.in_sdf, in.sdf, in.px);
  c->e_r = e;
  const float e2 = e * e;
  const float log_prior = -t.weight * k::log_f32(e2 * e2 + t.param);
  c->log_post = c->log_post + log_prior;
}

// Depth agreement where both silhouettes cover: both depths relative to
// their nearest point, in crop widths; the differences aligned at their
// median (a stray nearest point only shifts them) and clipped, then their
// mean absolute value times w. weight = w, param = the clip.
void depth_residual(const ScoreTerm& t, const ScoreInput& in, Candidate* c) {
  if (!(in.fit.side > 0.0f)) return;
  float* diff = in.scratch[0];  // in pixel order
  float* sel = in.scratch[1];
  const int n = k::depth_differences(in.in_depth, in.in_mask, in.silhouette, in.depth, in.px,
                                     in.depth_near, in.fit.side, diff);
  if (n == 0) return;
  // The n/2-th order statistic, on a copy (the select overwrites it); the
  // sum runs over diff in pixel order, so the bits are fixed.
  std::memcpy(sel, diff, sizeof(float) * size_t(n));
  const float med = k::nth_smallest_f32(sel, n, n / 2);
  const float clip = t.param;
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) {
    const float a = __builtin_fabsf(diff[i] - med);
    sum = sum + (a < clip ? a : clip);
  }
  c->log_post = c->log_post - t.weight * (sum / float(n));
}

void add(Verifier* v, TermFn fn, float weight, float param, const char* name, float max_score) {
  v->term[v->n_terms++] = ScoreTerm{fn, weight, param, name, max_score};
  v->max_score = v->max_score + max_score;
}

}  // namespace

Status compose_verifier(const Options& o, Verifier* v, const char** why) {
  const char* unused = nullptr;
  if (why == nullptr) why = &unused;
  *v = Verifier{};
  if (!finite(o.prior_eps) || !(o.prior_eps > 0.0f))
    return refuse(why, "init: prior_eps must be finite and > 0");
  if (!finite(o.sdf_weight) || o.sdf_weight < 0.0f)
    return refuse(why, "init: sdf_weight must be finite and >= 0");
  if (!finite(o.depth_residual_weight) || o.depth_residual_weight < 0.0f)
    return refuse(why, "init: depth_residual_weight must be finite and >= 0");
  if (!finite(o.depth_residual_clip) || o.depth_residual_clip <= 0.0f)
    return refuse(why, "init: depth_residual_clip must be finite and > 0");
  if (o.mode == Mode::kLikelihood) return Status::kOk;  // paper eq. 9: no render

  v->renders = true;
  v->perspective = o.perspective;
  v->prior_only = o.mode == Mode::kUniformSdf;
  // e_R >= 0, so the prior is at most -w ln(eps).
  add(v, silhouette_prior, o.sdf_weight, o.prior_eps, "silhouette SDF prior (eq. 8)",
      -o.sdf_weight * k::log_f32(o.prior_eps));
  v->needs_sdf = true;
  if (o.depth_residual) {
    add(v, depth_residual, o.depth_residual_weight, o.depth_residual_clip, "depth residual", 0.0f);
    v->needs_depth = true;
  }
  return Status::kOk;
}

Status compose_completion(const Options& o, const ModelDesc& m, Completion* c, const char** why) {
  const char* unused = nullptr;
  if (why == nullptr) why = &unused;
  *c = Completion{};
  if (!o.completion) return Status::kOk;
  if (!finite(o.completion_lambda) || !(o.completion_lambda > 0.0f))
    return refuse(why, "init: completion_lambda must be finite and > 0");
  if (!finite(o.completion_weight) || o.completion_weight < 0.0f)
    return refuse(why, "init: completion_weight must be finite and >= 0");
  // Estimator::init drops completion where it does not apply (estimator.cpp,
  // applicable()); a caller composing by hand gets the reason.
  if (o.mode != Mode::kPosterior && o.mode != Mode::kUniformSdf)
    return refuse(why, "init: completion needs a mode that renders (posterior or uniform)");
  if (m.shape_dim > k::kCompleteMaxDim || m.grid % 2 != 0 || m.basis == nullptr)
    return refuse(why, "init: completion needs a shape dimension <= 64 and an even grid");
  c->enabled = true;
  c->lambda = o.completion_lambda;
  c->weight = o.completion_weight;
  return Status::kOk;
}

// Render (orthographic, fitted), align the crop's depth to it, label the
// grid, solve: the balanced residual (complete.h).
float completion_residual(const Completion& c, const CompletionInput& in, const float R[9],
                          float* coeff) {
  constexpr float kInf = __builtin_inff();
  const ModelDesc& m = *in.model;
  k::OrthoFit fit{};
  if (!ok(k::raycast_ortho_fitted(*in.shape, R, in.size, in.margin, in.depth, in.silhouette, &fit)))
    return kInf;
  k::CompleteAlign a{};
  if (!ok(k::complete_align(in.in_depth, in.in_mask, in.silhouette, in.depth, in.size, fit,
                            in.align_scratch, &a)))
    return kInf;
  k::CompleteLabels lab;
  lab.n_occ = in.n_occ;
  lab.n_free = in.n_free;
  // The alignment's median scratch is free again: the labels' surface table.
  if (!ok(k::complete_label(in.in_depth, in.classes, in.size, m.grid, R, a, &lab,
                            in.align_scratch)))
    return kInf;
  const k::CompleteModel cm{m.grid, m.shape_dim, m.basis, m.basis_scale, m.shape_mean};
  k::CompleteFit f;
  if (!ok(k::complete_solve_next(cm, *static_cast<const k::CompleteGram*>(in.gram), lab, in.prior,
                                 c.lambda, static_cast<k::CompleteState*>(in.state),
                                 in.solve_scratch, in.solve_floats, coeff, &f))) {
    static_cast<k::CompleteState*>(in.state)->valid = false;  // start the next one afresh
    return kInf;
  }
  return f.residual;
}

void completion_order(const Candidate* top, int n, int* order) {
  bool used[kMaxTopK] = {};
  if (n <= 0) return;
  order[0] = 0;
  used[0] = true;
  for (int i = 1; i < n; ++i) {
    const float* a = top[order[i - 1]].r_crop;
    int best = -1;
    float bd = 0.0f;
    for (int j = 0; j < n; ++j) {
      if (used[j]) continue;
      const float* b = top[j].r_crop;
      const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
      const float dd = dx * dx + dy * dy + dz * dz;
      if (best < 0 || dd < bd) {
        best = j;
        bd = dd;
      }
    }
    order[i] = best;
    used[best] = true;
  }
}

void completion_penalise(const Completion& c, Candidate* x) {
  if (c.weight > 0.0f && x->completion >= 0.0f) x->log_post = x->log_post - c.weight * x->completion;
}

void completion_rerank(const Completion& c, Candidate* top, int n) {
  auto key = [&](const Candidate& x) {
    return c.weight > 0.0f ? x.log_post : -x.completion;  // higher first
  };
  for (int i = 0; i < n; ++i) completion_penalise(c, &top[i]);
  detail::sort_desc_stable(top, n, key);
}

void verify(const Verifier& v, const ScoreInput& in, Candidate* c) {
  for (int i = 0; i < v.n_terms; ++i) v.term[i].apply(v.term[i], in, c);
}

}  // namespace hbeo
