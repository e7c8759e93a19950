#include "hbeo/estimator.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/rng.h"
#include "hbeo/kernels/sdf.h"
#include "hbeo/kernels/so3.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;

namespace {

constexpr float kNegInf = -__builtin_inff();
constexpr uint32_t kStreamMixture = 0;  // gmm3_sample stream
constexpr uint32_t kStreamUniform = 1;  // rng_uniform_quat stream
constexpr int kMaxBudget = 1 << 30;

bool finite(float x) { return (x - x) == 0.0f; }

// A candidate beats another on ln posterior; NaN never wins.
bool better(float a, float b) { return a > b; }

void pose_from_crop(const float ray_R[9], const float r_crop[3], Pose* out) {
  float Rc[9];
  k::so3_exp(r_crop, Rc);
  k::so3_mul(ray_R, Rc, out->R);
  k::so3_log(out->R, out->r);
}

// ln h(|r|), h(t) = (1 - cos t) / t^2: the Haar measure of SO(3) in axis-angle
// coordinates, up to a constant; h -> 1/2 - t^2/24 as t -> 0.
float log_haar(const float r[3]) {
  const float t2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  if (t2 < 1e-6f) return k::log_f32(0.5f - t2 / 24.0f);
  return k::log_f32((1.0f - k::cos_f32(k::sqrt_f32(t2))) / t2);
}

}  // namespace

#if !defined(HBEO_RUNTIME_XNNPACK)
namespace detail {
std::size_t xnn_net_bytes(const ModelDesc&) { return 0; }
Status xnn_net_init(void*, std::size_t, const ModelDesc&, const float*, float*,
                    float*, float*, void**, std::size_t*) {
  return Status::kBackendError;
}
Status xnn_net_run(void*) { return Status::kBackendError; }
void xnn_net_release(void*) {}
}  // namespace detail
#endif

Estimator::~Estimator() {
  if (backend_ != nullptr) detail::xnn_net_release(backend_);
}

Status Estimator::fail(Status s, const char* why) {
  message_ = why;
  return s;
}

Status Estimator::init(void* arena, std::size_t arena_size,
                       const ModelDesc* model, const Options& options) {
  if (backend_ != nullptr) {
    detail::xnn_net_release(backend_);
    backend_ = nullptr;
  }
  ready_ = false;
  begun_ = false;
  backend_used_ = 0;
  result_ = Result{};
  if (arena == nullptr) return fail(Status::kInvalidArgument, "init: arena is null");
  if (reinterpret_cast<std::uintptr_t>(arena) % 64 != 0)
    return fail(Status::kInvalidArgument, "init: arena must be 64-byte aligned");
  const char* why = nullptr;
  Status s = validate_model(model, &why);
  if (!ok(s)) return fail(s, why);
  const ModelDesc& m = *model;

  if (options.top_k < 1 || options.top_k > kMaxTopK)
    return fail(Status::kInvalidArgument, "init: top_k out of 1..kMaxTopK");
  if (!finite(options.prior_eps) || !(options.prior_eps > 0.0f))
    return fail(Status::kInvalidArgument, "init: prior_eps must be finite and > 0");
  if (!finite(options.sdf_weight) || options.sdf_weight < 0.0f)
    return fail(Status::kInvalidArgument, "init: sdf_weight must be finite and >= 0");
  if (!finite(options.depth_residual_weight) || options.depth_residual_weight < 0.0f)
    return fail(Status::kInvalidArgument, "init: depth_residual_weight must be finite and >= 0");
  if (!finite(options.depth_residual_clip) || options.depth_residual_clip <= 0.0f)
    return fail(Status::kInvalidArgument, "init: depth_residual_clip must be finite and > 0");
  switch (options.mode) {
    case Mode::kPosterior:
    case Mode::kLikelihood:
      if (m.head != HeadType::kMdn)
        return fail(Status::kInvalidArgument,
                    "init: posterior and likelihood modes need an mdn-head model");
      break;
    case Mode::kPointEstimate:
    case Mode::kUniformSdf:
      break;
    default:
      return fail(Status::kInvalidArgument, "init: unknown mode");
  }
  if (options.mirror_tta) {
    if (options.mode == Mode::kUniformSdf)
      return fail(Status::kInvalidArgument,
                  "init: mirror_tta needs the posterior, likelihood or point-estimate mode");
    if (m.head != HeadType::kMdn)
      return fail(Status::kInvalidArgument, "init: mirror_tta needs an mdn-head model");
    // begin() parks the mirrored pass's head outputs in the candidate-depth
    // buffer (one crop of floats) while the unmirrored pass runs.
    if (model_head_outputs(m) > m.input * m.input)
      return fail(Status::kInvalidArgument, "init: mirror_tta needs head outputs <= input^2");
  }
  if (options.backend != Backend::kReference && options.backend != Backend::kXnnpack)
    return fail(Status::kInvalidArgument, "init: unknown backend");
  if (options.backend == Backend::kXnnpack && detail::xnn_net_bytes(m) == 0)
    return fail(Status::kBackendError, "init: this build has no XNNPACK backend");

  ArenaPlan plan;
  s = plan_arena(m, options.backend, &plan);
  if (!ok(s)) return fail(s, "init: arena planning failed");
  if (arena_size < plan.total)
    return fail(Status::kScratchTooSmall, "init: arena smaller than arena_bytes(model)");

  uint8_t* a = static_cast<uint8_t*>(arena);
  arena_ = a;
  plan_ = plan;
  model_ = model;
  opt_ = options;
  act_[0] = reinterpret_cast<float*>(a + plan.act[0]);
  act_[1] = reinterpret_cast<float*>(a + plan.act[1]);
  head_ = reinterpret_cast<float*>(a + plan.head);
  in_depth_ = reinterpret_cast<float*>(a + plan.in_depth);
  crop_mask_ = a + plan.crop_mask;
  in_sdf_ = reinterpret_cast<float*>(a + plan.in_sdf);
  shape_ = reinterpret_cast<float*>(a + plan.shape);
  grid_ = reinterpret_cast<k::VoxelGrid*>(a + plan.grid);
  sil_ = a + plan.sil;
  cand_depth_ = reinterpret_cast<float*>(a + plan.cand_depth);
  cand_sdf_ = reinterpret_cast<float*>(a + plan.cand_sdf);
  sdf_scratch_ = a + plan.sdf_scratch;
  top_ = reinterpret_cast<Candidate*>(a + plan.top);
  grid_->g = 0;
  grid_->occupied = 0;

  if (options.backend == Backend::kXnnpack) {
    std::size_t used = 0;
    s = detail::xnn_net_init(a + plan.backend, plan.backend_bytes, m, in_depth_,
                             act_[0], act_[1], head_, &backend_, &used);
    if (!ok(s)) {
      backend_ = nullptr;
      return fail(s, "init: XNNPACK operator creation failed");
    }
    backend_used_ = used;
  }
  ready_ = true;
  message_ = "ok";
  return Status::kOk;
}

Status Estimator::run_network() {
  const ModelDesc& m = *model_;
  if (backend_ != nullptr) return detail::xnn_net_run(backend_);
  const float* in = in_depth_;
  for (int i = 0; i < m.n_layers; ++i) {
    const LayerDesc& l = m.layers[i];
    float* out = (i + 1 == m.n_layers) ? head_ : act_[i % 2];
    if (l.kind == LayerKind::kConv) {
      k::Conv2dShape cs{l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad};
      k::conv2d_f32(cs, in, l.weight, l.bias, l.act, out);
    } else {
      k::fc_f32(l.in_c, l.out_c, in, l.weight, l.bias, l.act, out);
    }
    in = out;
  }
  return Status::kOk;
}

Status Estimator::begin(const View& view, uint64_t seed, int budget_steps,
                        const k::VoxelGrid* known_shape) {
  begun_ = false;
  if (!ready_) return fail(Status::kNotReady, "begin: init has not succeeded");
  if (known_shape != nullptr && (known_shape->g != model_->grid || known_shape->occupied <= 0))
    return fail(Status::kInvalidArgument,
                "begin: the known shape must have the model's grid size and an occupied voxel");
  if (known_shape != nullptr && known_shape->g < 64) {
    const int g = known_shape->g;
    for (int i = 0; i < g * g; ++i)
      if ((known_shape->rows[i] >> g) != 0)
        return fail(Status::kInvalidArgument,
                    "begin: the known shape has bits beyond its grid (build it with voxel_grid_build_u8)");
  }
  if (budget_steps < 1) return fail(Status::kInvalidArgument, "begin: step budget must be >= 1");
  if (budget_steps > kMaxBudget) return fail(Status::kSizeTooLarge, "begin: step budget above 2^30");
  const ModelDesc& m = *model_;
  const int crop = m.input;

  k::AdapterParams ap;
  ap.crop = crop;
  ap.margin = m.adapter_margin;
  ap.background = m.adapter_background;
  Status s = k::adapt_view(view.image, view.camera, ap, in_depth_, crop_mask_, &info_);
  pinhole_ = view.camera.orthographic == 0;
  if (!ok(s)) {
    switch (s) {
      case Status::kEmptyMask: return fail(s, "begin: the mask has no object pixel");
      case Status::kMaskTooSmall: return fail(s, "begin: the mask's bounding box is below 2x2 pixels");
      case Status::kBadDepth: return fail(s, "begin: NaN, Inf, zero or negative depth inside the mask");
      case Status::kSizeTooLarge: return fail(s, "begin: image larger than the adapter bound");
      default: return fail(s, "begin: the adapter rejected the view (null pointer, size or camera)");
    }
  }

  const int hn = model_head_outputs(m);
  // Options::mirror_tta: the mirrored pass first; its head outputs wait in
  // cand_depth_ (free until the first step) while the unmirrored pass runs.
  const float* head_m = opt_.mirror_tta ? cand_depth_ : nullptr;
  gmm_mirror_ = k::Gmm3{};
  if (opt_.mirror_tta) {
    k::mirror_columns_f32(in_depth_, crop, crop);
    s = run_network();
    k::mirror_columns_f32(in_depth_, crop, crop);
    if (!ok(s)) return fail(s, "begin: network backend failed");
    std::memcpy(cand_depth_, head_, sizeof(float) * size_t(hn));
  }
  s = run_network();
  if (!ok(s)) return fail(s, "begin: network backend failed");
  for (int i = 0; i < hn; ++i)
    if (!finite(head_[i]) || (head_m != nullptr && !finite(head_m[i])))
      return fail(Status::kBadModel, "begin: the network produced NaN or Inf");
  const float* coeff = head_;
  const float* logits = head_ + m.shape_dim;
  const float* pose = logits + m.n_classes;

  // Shape: paper eq. 2, then the occupancy grid the raycaster walks. The
  // likelihood mode never raycasts, so it decodes no shape.
  const int g = m.grid;
  const int nvox = g * g * g;
  grid_->occupied = 0;
  if (opt_.mode != Mode::kLikelihood) {
    k::decode_s8_f32(m.shape_dim, nvox, m.basis, m.basis_scale, m.shape_mean, coeff, shape_);
    if (head_m != nullptr) {
      // The mirrored pass's occupancy (act_[0] holds >= a grid: plan_arena),
      // mirrored back in z (index x + g (y + g z)), averaged in.
      float* occ_m = act_[0];
      k::decode_s8_f32(m.shape_dim, nvox, m.basis, m.basis_scale, m.shape_mean, head_m, occ_m);
      for (int z = 0; z < g; ++z)
        for (int i = 0; i < g * g; ++i) {
          float& o = shape_[i + g * g * z];
          o = 0.5f * (o + occ_m[i + g * g * (g - 1 - z)]);
        }
    }
    s = k::voxel_grid_build_f32(shape_, m.grid, m.shape_threshold, grid_);
    if (!ok(s)) return fail(s, "begin: voxel grid build failed");
    if (known_shape != nullptr) *grid_ = *known_shape;
  }
  const bool needs_shape = opt_.mode == Mode::kPosterior || opt_.mode == Mode::kUniformSdf;
  if (needs_shape && grid_->occupied == 0)
    return fail(Status::kEmptyMask, "begin: the decoded shape is empty (no voxel above shape_threshold)");

  if (m.head == HeadType::kMdn) {
    const int K = m.mdn_k;
    k::gmm3_from_logits(K, pose, pose + K, pose + 4 * K, m.mdn_var_eps, &gmm_);
    if (head_m != nullptr) {
      const float* pm = head_m + m.shape_dim + m.n_classes;
      k::gmm3_from_logits(K, pm, pm + K, pm + 4 * K, m.mdn_var_eps, &gmm_mirror_);
    }
    // Stable insertion sort: highest weight first, lower index on ties.
    for (int i = 0; i < K; ++i) order_[i] = i;
    for (int i = 1; i < K; ++i) {
      int v = order_[i], j = i;
      while (j > 0 && gmm_.weight[order_[j - 1]] < gmm_.weight[v]) {
        order_[j] = order_[j - 1];
        --j;
      }
      order_[j] = v;
    }
  } else {
    gmm_ = k::Gmm3{};
    for (int i = 0; i < 3; ++i) point_r_[i] = pose[i];
  }

  if (opt_.mode != Mode::kLikelihood) {
    s = k::sdf_f32_u8(crop_mask_, crop, crop, in_sdf_, sdf_scratch_, plan_.sdf_scratch_bytes);
    if (!ok(s)) {
      return fail(s, s == Status::kDegenerateMask
                         ? "begin: the input crop has no background pixel (SDF undefined)"
                         : "begin: input SDF failed");
    }
  }

  seed_ = seed;
  budget_ = opt_.mode == Mode::kPointEstimate ? 1 : budget_steps;
  steps_ = 0;
  n_top_ = 0;
  mle_ = Candidate{};
  mle_.log_lik = kNegInf;
  mle_.log_post = kNegInf;
  mle_.e_r = -1.0f;
  mle_.step = -1;
  last_ = mle_;

  result_ = Result{};
  result_.status = Status::kOk;
  result_.budget = budget_;
  result_.n_classes = m.n_classes;
  k::softmax_f32(m.n_classes, logits, result_.class_prob);
  if (head_m != nullptr) {
    float pm[kMaxClasses];
    k::softmax_f32(m.n_classes, head_m + m.shape_dim, pm);
    for (int i = 0; i < m.n_classes; ++i)
      result_.class_prob[i] = 0.5f * (result_.class_prob[i] + pm[i]);
  }
  int best = 0;
  for (int i = 1; i < m.n_classes; ++i)
    if (result_.class_prob[i] > result_.class_prob[best]) best = i;
  result_.class_id = best;
  result_.shape_dim = m.shape_dim;
  result_.shape = head_;
  for (int i = 0; i < 9; ++i) result_.ray_R[i] = info_.ray_R[i];
  begun_ = true;
  message_ = "ok";
  return Status::kOk;
}

void Estimator::candidate_pose(int i, float r[3], float* log_lik) {
  const ModelDesc& m = *model_;
  const bool mdn = m.head == HeadType::kMdn;
  if (opt_.mode == Mode::kPointEstimate && mdn && opt_.mirror_tta) {
    // The 2K component means (the plain pass's by weight, then the mirrored
    // pass's mapped back, by index): the one where the mixed density is
    // highest; the earlier one on ties.
    float best = kNegInf;
    for (int j = 0; j < 2 * m.mdn_k; ++j) {
      float rj[3];
      if (j < m.mdn_k)
        for (int a = 0; a < 3; ++a) rj[a] = gmm_.mean[order_[j]][a];
      else
        k::so3_mirror_lateral(gmm_mirror_.mean[j - m.mdn_k], rj);
      const float d = log_density(rj);
      if (j == 0 || better(d, best)) {
        best = d;
        for (int a = 0; a < 3; ++a) r[a] = rj[a];
      }
    }
  } else if (opt_.mode == Mode::kPointEstimate) {
    const float* src = mdn ? gmm_.mean[order_[0]] : point_r_;
    for (int a = 0; a < 3; ++a) r[a] = src[a];
  } else if (opt_.mode == Mode::kUniformSdf) {
    float q[4], R[9];
    k::rng_uniform_quat(seed_, kStreamUniform, static_cast<uint64_t>(i), q);
    k::quat_to_matrix(q, R);
    k::so3_log(R, r);
  } else if (opt_.means_first && i < m.mdn_k) {
    for (int a = 0; a < 3; ++a) r[a] = gmm_.mean[order_[i]][a];
  } else if (opt_.mirror_tta && (i & 1) != 0) {
    float rm[3];
    k::gmm3_sample(gmm_mirror_, seed_, kStreamMixture, static_cast<uint64_t>(i), rm);
    k::so3_mirror_lateral(rm, r);
  } else {
    k::gmm3_sample(gmm_, seed_, kStreamMixture, static_cast<uint64_t>(i), r);
  }
  // Paper eq. 3; a regression head has no density (constant 0).
  *log_lik = mdn ? log_density(r) : 0.0f;
  if (!(*log_lik == *log_lik)) *log_lik = kNegInf;
}

float Estimator::log_density(const float r[3]) const {
  const float a = k::gmm3_log_density(gmm_, r);
  if (!opt_.mirror_tta) return a;
  float rm[3];
  k::so3_mirror_lateral(r, rm);
  // The mirrored pass's density, moved to r's coordinates: r -> rm keeps the
  // Haar measure, so its Jacobian is h(|r|) / h(|rm|).
  const float b = k::gmm3_log_density(gmm_mirror_, rm) + (log_haar(r) - log_haar(rm));
  // ln(exp(a) / 2 + exp(b) / 2), largest term first.
  const float hi = a > b ? a : b, lo = a > b ? b : a;
  if (hi == kNegInf) return kNegInf;
  return hi + k::log1p_f32(k::exp_f32(lo - hi)) - 0.693147182f;
}

void Estimator::insert_top(const Candidate& c) {
  const int cap = opt_.top_k;
  if (n_top_ == cap && !better(c.log_post, top_[n_top_ - 1].log_post)) return;
  int j = n_top_ < cap ? n_top_++ : cap - 1;
  // Strictly better moves up, so an earlier step wins ties.
  while (j > 0 && better(c.log_post, top_[j - 1].log_post)) {
    top_[j] = top_[j - 1];
    --j;
  }
  top_[j] = c;
}

void Estimator::publish() {
  result_.steps_done = steps_;
  result_.n_top = n_top_;
  for (int i = 0; i < n_top_; ++i) result_.top[i] = top_[i];
  if (n_top_ > 0) pose_from_crop(info_.ray_R, top_[0].r_crop, &result_.map);
  if (mle_.step >= 0) {
    result_.mle_candidate = mle_;
    pose_from_crop(info_.ray_R, mle_.r_crop, &result_.mle);
  }
}

Status Estimator::step() {
  if (!begun_) return fail(Status::kNotReady, "step: begin() has not succeeded");
  if (steps_ >= budget_) return Status::kBudgetExhausted;
  const ModelDesc& m = *model_;
  const int crop = m.input;
  const int px = crop * crop;

  Candidate c{};
  c.step = steps_;
  candidate_pose(steps_, c.r_crop, &c.log_lik);
  c.e_r = -1.0f;
  c.log_post = c.log_lik;

  if (opt_.mode != Mode::kLikelihood && grid_->occupied > 0) {
    float R[9];
    k::so3_exp(c.r_crop, R);
    k::OrthoFit fit{};
    const bool persp = opt_.perspective && pinhole_;
    float* depth = (opt_.depth_residual || persp) ? cand_depth_ : nullptr;
    float e = __builtin_inff();
    Status s = Status::kOk;
    if (persp) {
      const k::PinholeCrop pc{info_.d_min, info_.d_mean, info_.metric_width};
      s = k::raycast_pinhole_fitted(*grid_, R, crop, m.adapter_margin, pc, depth, sil_, &fit);
    } else {
      s = k::raycast_ortho_fitted(*grid_, R, crop, m.adapter_margin, depth, sil_, &fit);
    }
    if (ok(s)) {
      s = k::sdf_f32_u8(sil_, crop, crop, cand_sdf_, sdf_scratch_, plan_.sdf_scratch_bytes);
    }
    // Paper eq. 7: Frobenius norm of the SDF difference at the crop size.
    if (ok(s)) e = k::sdf_error_frobenius(in_sdf_, cand_sdf_, px);
    c.e_r = e;
    // Paper eq. 8 in logs: ln prior = -ln(e^4 + eps).
    float e2 = e * e;
    // sdf_weight 1 (the paper) multiplies by one: the same bits as without it.
    float log_prior = -opt_.sdf_weight * k::log_f32(e2 * e2 + opt_.prior_eps);
    float base = opt_.mode == Mode::kUniformSdf ? 0.0f : c.log_lik;
    // Paper eq. 10 in logs.
    c.log_post = base + log_prior;
    if (opt_.depth_residual && ok(s) && fit.side > 0.0f) {
      // Depth agreement where both silhouettes cover: both depths relative
      // to their nearest point, in crop widths; the differences aligned at
      // their median (a stray nearest point only shifts them) and clipped,
      // then their mean absolute value. cand_sdf_ is free again (e is
      // taken), and so is the candidate's depth once diff holds it.
      float zmin = __builtin_inff();
      for (int p = 0; p < px; ++p)
        if (sil_[p] != 0 && depth[p] < zmin) zmin = depth[p];
      float* diff = cand_sdf_;  // in pixel order
      int n = 0;
      for (int p = 0; p < px; ++p) {
        if (sil_[p] == 0 || crop_mask_[p] == 0) continue;
        diff[n++] = in_depth_[p] - (depth[p] - zmin) / fit.side;
      }
      if (n > 0) {
        // The n/2-th order statistic, on a copy: the same value whatever the
        // algorithm. The sum runs over diff in pixel order, not in the order
        // nth_element left behind (which is the library's own), so the bits
        // are the same too.
        float* sel = depth;
        std::memcpy(sel, diff, sizeof(float) * size_t(n));
        std::nth_element(sel, sel + n / 2, sel + n);
        const float med = sel[n / 2];
        const float clip = opt_.depth_residual_clip;
        float sum = 0.0f;
        for (int i = 0; i < n; ++i) {
          const float a = __builtin_fabsf(diff[i] - med);
          sum = sum + (a < clip ? a : clip);
        }
        c.log_post = c.log_post - opt_.depth_residual_weight * (sum / float(n));
      }
    }
  }
  if (!(c.log_post == c.log_post)) c.log_post = kNegInf;

  insert_top(c);
  last_ = c;
  // Paper eq. 9: the MLE is the sample with the highest mixture density.
  if (mle_.step < 0 || c.log_lik > mle_.log_lik) mle_ = c;
  ++steps_;
  publish();
  return Status::kOk;
}

Status Estimator::run(ClockFn clock, void* clock_ctx, uint64_t deadline_ns) {
  if (!begun_) return fail(Status::kNotReady, "run: begin() has not succeeded");
  while (steps_ < budget_) {
    if (clock != nullptr && steps_ > 0 && clock(clock_ctx) >= deadline_ns) {
      result_.status = Status::kDeadline;
      return Status::kDeadline;
    }
    Status s = step();
    if (!ok(s)) return s;
  }
  return Status::kOk;
}

Status Estimator::estimate(const View& view, const Budget& budget,
                           uint64_t seed, Result* out) {
  if (out == nullptr) return fail(Status::kInvalidArgument, "estimate: result pointer is null");
  Status s = begin(view, seed, budget.steps);
  if (ok(s)) s = run(budget.clock, budget.clock_ctx, budget.deadline_ns);
  if (ok(s) || s == Status::kDeadline) {
    *out = result_;
  } else {
    *out = Result{};
    out->status = s;
  }
  return s;
}

}  // namespace hbeo
