// hbeo::Estimator: begin() turns a view into a frame (adapter, network
// passes, shape, pose density, input SDF); each step() draws one candidate
// with the proposal, renders it and scores it with the verifier terms
// (pipeline.h, renderer.h). The parts are composed once, at init().
#include "hbeo/estimator.h"

#include <cstdint>
#include <cstring>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/depth.h"
#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/sdf.h"
#include "hbeo/kernels/so3.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;
using detail::finite;

namespace {

constexpr float kNegInf = -__builtin_inff();
constexpr int kMaxBudget = 1 << 30;

// A candidate beats another on ln posterior; NaN never wins.
bool better(float a, float b) { return a > b; }

void pose_from_crop(const float ray_R[9], const float r_crop[3], Pose* out) {
  float Rc[9];
  k::so3_exp(r_crop, Rc);
  k::so3_mul(ray_R, Rc, out->R);
  k::so3_log(out->R, out->r);
}

// R R^T = I and det R = +1 within tol, every entry finite.
bool is_rotation(const float R[9], float tol) {
  for (int i = 0; i < 9; ++i)
    if (!finite(R[i])) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] + R[3 * i + 2] * R[3 * j + 2];
      if (__builtin_fabsf(d - (i == j ? 1.0f : 0.0f)) > tol) return false;
    }
  const float det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                    R[2] * (R[3] * R[7] - R[4] * R[6]);
  return __builtin_fabsf(det - 1.0f) <= tol;
}

bool valid_pose(const Pose& p) {
  for (float v : p.r)
    if (!finite(v)) return false;
  const float t2 = p.r[0] * p.r[0] + p.r[1] * p.r[1] + p.r[2] * p.r[2];
  return t2 <= 3.14159274f * 3.14159274f * 1.0001f && is_rotation(p.R, 1e-3f);
}

const char* adapter_message(Status s) {
  switch (s) {
    case Status::kEmptyMask: return "begin: the mask has no object pixel";
    case Status::kMaskTooSmall: return "begin: the mask's bounding box is below 2x2 pixels";
    case Status::kBadDepth: return "begin: NaN, Inf, zero or negative depth inside the mask";
    case Status::kSizeTooLarge: return "begin: image larger than the adapter bound";
    default: return "begin: the adapter rejected the view (null pointer, size or camera)";
  }
}

// The options as they run with this model: a choice that does not apply to
// the mode or the model is dropped (options() reports it), so the defaults
// work everywhere the paper's configuration does. Test-time mirroring needs a
// mixture to mirror (an mdn head, not the uniform baseline); shape completion
// re-ranks rendered candidates (posterior or uniform mode) and needs a shape
// dimension of at most 64 and an even grid. The perspective verifier stays:
// it applies per view (pinhole views only).
Options applicable(Options o, const ModelDesc& m) {
  const bool mdn = m.head == HeadType::kMdn;
  if (o.mode == Mode::kUniformSdf || !mdn) o.mirror_tta = false;
  const bool renders = o.mode == Mode::kPosterior || o.mode == Mode::kUniformSdf;
  if (!renders || m.shape_dim > k::kCompleteMaxDim || m.grid % 2 != 0 || m.basis == nullptr)
    o.completion = false;
  if (!renders) o.refine_steps = 0;
  if (!renders) o.retrieval_candidates = 0;
  return o;
}

}  // namespace

#if !defined(HBEO_RUNTIME_XNNPACK)
namespace detail {
std::size_t xnn_net_bytes(const ModelDesc&) { return 0; }
Status xnn_net_init(void*, std::size_t, const ModelDesc&, const float*, float* const*, void**,
                    std::size_t*) {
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

// After a failed begin() the result holds no pose and says why.
Status Estimator::fail_begin(Status s, const char* why) {
  begun_ = false;
  result_ = Result{};
  result_.status = s;
  return fail(s, why);
}

Status Estimator::init(void* arena, std::size_t arena_size, const ModelDesc* model,
                       const Options& requested) {
  if (backend_ != nullptr) {
    detail::xnn_net_release(backend_);
    backend_ = nullptr;
  }
  ready_ = false;
  begun_ = false;
  library_ = nullptr;
  backend_used_ = 0;
  result_ = Result{};
  frame_ = FrameState{};
  if (arena == nullptr) return fail(Status::kInvalidArgument, "init: arena is null");
  if (reinterpret_cast<std::uintptr_t>(arena) % 64 != 0)
    return fail(Status::kInvalidArgument, "init: arena must be 64-byte aligned");
  const char* why = nullptr;
  Status s = validate_model(model, &why);
  if (!ok(s)) return fail(s, why);
  const ModelDesc& m = *model;
  const Options options = applicable(requested, m);
  if (options.top_k < 1 || options.top_k > kMaxTopK)
    return fail(Status::kInvalidArgument, "init: top_k out of 1..kMaxTopK");
  if (!ok(s = compose_verifier(options, &verifier_, &why))) return fail(s, why);
  if (!ok(s = compose_proposal(options, m, &proposal_, &why))) return fail(s, why);
  if (!ok(s = compose_completion(options, m, &completion_, &why))) return fail(s, why);
  if (!ok(s = compose_refinement(options, &refine_, &why))) return fail(s, why);
  if (options.retrieval_candidates < 0 || options.retrieval_candidates > kMaxRetrievalCandidates)
    return fail(Status::kInvalidArgument, "init: retrieval_candidates out of 0..kMaxRetrievalCandidates");
  if (!(options.top_k_separation_deg >= 0.0f && options.top_k_separation_deg <= 180.0f))
    return fail(Status::kInvalidArgument, "init: top_k_separation_deg out of [0, 180]");
  if (options.backend != Backend::kReference && options.backend != Backend::kXnnpack)
    return fail(Status::kInvalidArgument, "init: unknown backend");
  if (options.backend == Backend::kXnnpack && detail::xnn_net_bytes(m) == 0)
    return fail(Status::kBackendError, "init: this build has no XNNPACK backend");
  if (options.workers < 1 || options.workers > kMaxWorkers)
    return fail(Status::kInvalidArgument, "init: workers out of 1..kMaxWorkers");
  if (options.workers > 1 && options.parallel_for == nullptr)
    return fail(Status::kInvalidArgument, "init: workers > 1 needs a parallel_for");
  if (!ok(plan_arena(m, options.backend, &plan_, options.workers)))
    return fail(Status::kBadModel, "init: arena planning failed");
  if (arena_size < plan_.total)
    return fail(Status::kScratchTooSmall, "init: arena smaller than arena_bytes(model, backend, workers)");

  arena_ = static_cast<uint8_t*>(arena);
  model_ = model;
  opt_ = options;
  library_ = m.library;  // validate_model checked it
  // Two rotations are within the separation angle t when tr(R1^T R2) =
  // 1 + 2 cos(angle) exceeds 1 + 2 cos t (computed once, with the kernels'
  // own cosine: the same bits on every build, and no libm on the target).
  separation_trace_ = 1.0f + 2.0f * k::cos_f32(options.top_k_separation_deg * (3.14159265358979f / 180.0f));
  top_ = buf<Candidate>(kBufTop);
  if (completion_.enabled) {
    const k::CompleteModel cm{m.grid, m.shape_dim, m.basis, m.basis_scale, m.shape_mean};
    if (!ok(k::complete_gram(cm, buf<k::CompleteGram>(kBufCompleteGram),
                             buf<void>(kBufCompleteGramScratch))))
      return fail(Status::kBadModel, "init: completion Gram failed");
  }
  if (options.backend == Backend::kXnnpack) {
    float* outs[kMaxLayers];
    for (int i = 0; i + 1 < m.n_layers; ++i) outs[i] = buf<float>(ArenaBuf(kBufLayer0 + i));
    outs[m.n_layers - 1] = buf<float>(kBufHead);
    std::size_t used = 0;
    s = detail::xnn_net_init(arena_ + plan_.offset(kBufBackend), plan_.bytes(kBufBackend), m,
                             buf<float>(kBufCropDepth), outs, &backend_, &used);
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
  if (backend_ != nullptr) return detail::xnn_net_run(backend_);
  const ModelDesc& m = *model_;
  const float* in = buf<float>(kBufCropDepth);
  for (int i = 0; i < m.n_layers; ++i) {
    const LayerDesc& l = m.layers[i];
    float* out = i + 1 == m.n_layers ? buf<float>(kBufHead) : buf<float>(ArenaBuf(kBufLayer0 + i));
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

Status Estimator::check_begin_args(const k::VoxelGrid* known, int budget_steps) {
  if (known != nullptr && (known->g != model_->grid || known->occupied <= 0))
    return fail_begin(Status::kInvalidArgument,
                      "begin: the known shape must have the model's grid size and an occupied voxel");
  if (known != nullptr && known->g < 64) {
    for (int i = 0; i < known->g * known->g; ++i)
      if ((known->rows[i] >> known->g) != 0)
        return fail_begin(Status::kInvalidArgument,
                          "begin: the known shape has bits beyond its grid (build it with voxel_grid_build_u8)");
  }
  if (budget_steps < 1) return fail_begin(Status::kInvalidArgument, "begin: step budget must be >= 1");
  if (budget_steps > kMaxBudget) return fail_begin(Status::kSizeTooLarge, "begin: step budget above 2^30");
  return Status::kOk;
}

Status Estimator::adapt(const View& view) {
  const ModelDesc& m = *model_;
  k::AdapterParams ap;
  ap.crop = m.input;
  ap.margin = m.adapter_margin;
  ap.background = m.adapter_background;
  k::AdapterInfo& info = frame_.adapter;
  const bool pinhole = view.camera.orthographic == 0;
  // With Options::rectify on a pinhole view the network reads the rectified
  // crop (kBufCropDepth) and the adapter's own crop goes to kBufViewDepth,
  // which the perspective verifier reads; the orthographic verifier reads
  // the rectified crop.
  const bool rectify = pinhole && opt_.rectify;
  float* view_depth = buf<float>(rectify ? kBufViewDepth : kBufCropDepth);
  uint8_t* view_mask = buf<uint8_t>(rectify ? kBufViewMask : kBufCropMask);
  Status s = k::adapt_view(view.image, view.camera, ap, view_depth, view_mask, &info);
  if (!ok(s)) return fail_begin(s, adapter_message(s));
  if (!is_rotation(info.ray_R, 1e-4f))
    return fail_begin(Status::kInvalidArgument,
                      "begin: the camera gives no rotation to the crop (principal point or focal length)");
  if (pinhole && !(finite(info.metric_width) && info.metric_width > 0.0f && finite(info.d_mean) &&
                   info.d_min > 0.0f))
    return fail_begin(Status::kBadDepth, "begin: the crop's metric size is not finite and positive");
  frame_.rectify = k::RectifyInfo{};
  if (rectify) {
    s = k::rectify_view(view.image, view.camera, ap, info, buf<float>(kBufCropDepth),
                        buf<uint8_t>(kBufCropMask), &frame_.rectify);
    if (!ok(s)) return fail_begin(s, "begin: the rectified crop failed (camera or depth)");
  }
  const bool verify_view = rectify && verifier_.perspective;
  frame_.crop_depth = verify_view ? view_depth : buf<float>(kBufCropDepth);
  frame_.crop_mask = verify_view ? view_mask : buf<uint8_t>(kBufCropMask);
  frame_.net_depth = buf<float>(kBufCropDepth);
  frame_.net_mask = buf<uint8_t>(kBufCropMask);
  // A crop the verifier and the pose cannot stand on: no object pixel left
  // after resampling, or a camera whose numbers give no rotation or scale.
  int n = 0;
  for (int p = 0; p < m.input * m.input; ++p) n += frame_.crop_mask[p] != 0;
  if (n == 0) return fail_begin(Status::kEmptyMask, "begin: no object pixel is left in the crop");
  frame_.camera = crop_camera(m, info, pinhole, verifier_.perspective);
  return Status::kOk;
}

// The plain pass and, with Options::mirror_tta, first the mirrored one (its
// head outputs kept in their own buffer while the plain pass runs).
Status Estimator::run_passes() {
  const ModelDesc& m = *model_;
  const int hn = model_head_outputs(m);
  float* head = buf<float>(kBufHead);
  float* head_m = opt_.mirror_tta ? buf<float>(kBufHeadMirror) : nullptr;
  if (head_m != nullptr) {
    float* crop = buf<float>(kBufCropDepth);
    k::mirror_columns_f32(crop, m.input, m.input);
    Status s = run_network();
    k::mirror_columns_f32(crop, m.input, m.input);
    if (!ok(s)) return fail_begin(s, "begin: network backend failed");
    std::memcpy(head_m, head, sizeof(float) * size_t(hn));
  }
  Status s = run_network();
  if (!ok(s)) return fail_begin(s, "begin: network backend failed");
  for (int i = 0; i < hn; ++i)
    if (!finite(head[i]) || (head_m != nullptr && !finite(head_m[i])))
      return fail_begin(Status::kBadModel, "begin: the network produced NaN or Inf");
  frame_.head = head;
  frame_.head_mirror = head_m;
  return Status::kOk;
}

// Paper eq. 2, then the occupancy grid the renderer walks; the mirrored
// pass's occupancy is mirrored back in z (index x + g (y + g z)) and
// averaged in. The likelihood mode renders nothing, so it decodes no shape.
Status Estimator::build_shape(const k::VoxelGrid* known) {
  const ModelDesc& m = *model_;
  k::VoxelGrid* grid = buf<k::VoxelGrid>(kBufGrid);
  frame_.shape = nullptr;
  if (!verifier_.renders) return Status::kOk;
  const int g = m.grid;
  float* occ = buf<float>(kBufOccupancy);
  decode_shape(m, frame_.head, occ, nullptr);
  if (frame_.head_mirror != nullptr) {
    float* occ_m = buf<float>(kBufOccupancyMirror);
    decode_shape(m, frame_.head_mirror, occ_m, nullptr);
    for (int z = 0; z < g; ++z)
      for (int i = 0; i < g * g; ++i) {
        float& o = occ[i + g * g * z];
        o = 0.5f * (o + occ_m[i + g * g * (g - 1 - z)]);
      }
  }
  Status s = k::voxel_grid_build_f32(occ, g, m.shape_threshold, grid);
  if (!ok(s)) return fail_begin(s, "begin: voxel grid build failed");
  if (known != nullptr) *grid = *known;
  // Shape retrieval: the exemplars to try, by their IoU with the decoded
  // shape (the sampling steps still raycast the decoded one).
  select_n_ = 0;
  select_lib_ = library_;  // the phase uses the library of this begin(), whatever is set later
  if (known == nullptr && library_ != nullptr && opt_.retrieval_candidates > 0)
    select_n_ = rank_exemplars(*library_, *grid, class_of_frame(), opt_.retrieval_candidates, select_idx_,
                               select_iou_);
  const bool needs_shape = opt_.mode == Mode::kPosterior || opt_.mode == Mode::kUniformSdf;
  if (needs_shape && grid->occupied == 0)
    return fail_begin(Status::kEmptyMask,
                      "begin: the decoded shape is empty (no voxel above shape_threshold)");
  frame_.shape = grid;
  return Status::kOk;
}

// The pose density of each pass and the plain pass's components by weight
// (stable insertion sort: highest first, lower index on ties).
void Estimator::build_density() {
  const ModelDesc& m = *model_;
  PoseDensity& d = frame_.density;
  d = PoseDensity{};
  if (m.head != HeadType::kMdn) {
    const float* pose = frame_.head + m.shape_dim + m.n_classes;
    for (int i = 0; i < 3; ++i) point_r_[i] = pose[i];
    return;
  }
  const int K = m.mdn_k;
  const float* heads[2] = {frame_.head, frame_.head_mirror};
  d.n_passes = frame_.head_mirror != nullptr ? 2 : 1;
  for (int p = 0; p < d.n_passes; ++p) {
    const float* pose = heads[p] + m.shape_dim + m.n_classes;
    k::gmm3_from_logits(K, pose, pose + K, pose + 4 * K, m.mdn_var_eps, &d.pass[p]);
  }
  for (int i = 0; i < K; ++i) order_[i] = i;
  for (int i = 1; i < K; ++i) {
    int v = order_[i], j = i;
    while (j > 0 && d.pass[0].weight[order_[j - 1]] < d.pass[0].weight[v]) {
      order_[j] = order_[j - 1];
      --j;
    }
    order_[j] = v;
  }
}

Status Estimator::prepare_input_sdf() {
  frame_.crop_sdf = nullptr;
  if (!verifier_.renders) return Status::kOk;
  float* sdf = buf<float>(kBufInputSdf);
  Status s = mask_sdf(frame_.crop_mask, model_->input, sdf, buf<void>(kBufSdfScratch),
                      plan_.bytes(kBufSdfScratch));
  if (!ok(s))
    return fail_begin(s, s == Status::kDegenerateMask
                             ? "begin: the input crop has no background pixel (SDF undefined)"
                             : "begin: input SDF failed");
  frame_.crop_sdf = sdf;
  return Status::kOk;
}

// The class probabilities (the mean over the passes) into prob, and the
// class (the first of the highest).
int Estimator::class_probabilities(float* prob) const {
  const ModelDesc& m = *model_;
  k::softmax_f32(m.n_classes, frame_.head + m.shape_dim, prob);
  if (frame_.head_mirror != nullptr) {
    float pm[kMaxClasses];
    k::softmax_f32(m.n_classes, frame_.head_mirror + m.shape_dim, pm);
    for (int i = 0; i < m.n_classes; ++i) prob[i] = 0.5f * (prob[i] + pm[i]);
  }
  int best = 0;
  for (int i = 1; i < m.n_classes; ++i)
    if (prob[i] > prob[best]) best = i;
  return best;
}

int Estimator::class_of_frame() const {
  float prob[kMaxClasses];
  return class_probabilities(prob);
}

// The class probabilities, the class and the shape coefficients of the
// network's passes.
void Estimator::classify(Result* r) const {
  const ModelDesc& m = *model_;
  r->n_classes = m.n_classes;
  r->class_id = class_probabilities(r->class_prob);
  r->shape_dim = m.shape_dim;
  r->shape = frame_.head;
  for (int i = 0; i < 9; ++i) r->ray_R[i] = frame_.adapter.ray_R[i];
}

// Options::pose_classes_only: a class without a pose ends begin() here,
// before the shape decode, with the class in the result and no pose.
Status Estimator::check_pose_class() {
  if (!opt_.pose_classes_only || model_->no_pose_classes == 0) return Status::kOk;
  Result r{};
  classify(&r);
  if (!(model_->no_pose_classes >> r.class_id & 1u)) return Status::kOk;
  begun_ = false;
  r.status = Status::kPoseUnsupported;
  result_ = r;
  frame_.shape = nullptr;  // not decoded for this view
  frame_.crop_sdf = nullptr;
  return fail(Status::kPoseUnsupported, "begin: the model gives no pose for the object's class (Result::class_id)");
}

// An empty candidate list and a result with the class probabilities but no
// pose yet.
void Estimator::reset_candidates(uint64_t seed, int budget_steps) {
  seed_ = seed;
  budget_ = opt_.mode == Mode::kPointEstimate ? 1 : budget_steps;
  steps_ = 0;
  pruned_ = 0;
  n_top_ = 0;
  completing_ = -1;
  selecting_ = -1;
  refining_ = false;
  refine_state_ = RefineState{};
  mle_ = Candidate{};
  mle_.log_lik = kNegInf;
  mle_.log_post = kNegInf;
  mle_.e_r = -1.0f;
  mle_.step = -1;

  result_ = Result{};
  result_.status = Status::kNoCandidate;
  result_.budget = budget_;
  classify(&result_);
}

Status Estimator::begin(const View& view, uint64_t seed, int budget_steps,
                        const k::VoxelGrid* known_shape) {
  begun_ = false;
  if (!ready_) return fail(Status::kNotReady, "begin: init has not succeeded");
  Status s = check_begin_args(known_shape, budget_steps);
  if (ok(s)) s = adapt(view);
  if (ok(s)) s = run_passes();
  if (ok(s)) s = check_pose_class();
  if (ok(s)) s = build_shape(known_shape);
  known_ = known_shape != nullptr;
  if (ok(s)) build_density();
  if (ok(s)) s = prepare_input_sdf();
  if (!ok(s)) return s;
  reset_candidates(seed, budget_steps);
  begun_ = true;
  message_ = "ok";
  return Status::kOk;
}

// The candidate buffers of one worker: worker 0's are the plan's own, the
// others' are slices of kBufWorkers (arena.cpp lays them out the same way).
Estimator::StepScratch Estimator::step_scratch(int worker) const {
  if (worker == 0)
    return StepScratch{buf<uint8_t>(kBufSilhouette), buf<float>(kBufCandDepth), buf<float>(kBufCandSdf),
                       buf<float>(kBufResidual),     buf<float>(kBufResidualSort), buf<void>(kBufSdfScratch),
                       plan_.bytes(kBufSdfScratch)};
  const std::size_t px = std::size_t(model_->input) * model_->input;
  auto up = [](std::size_t x) { return (x + 63) / 64 * 64; };
  uint8_t* b = arena_ + plan_.offset(kBufWorkers) + std::size_t(worker - 1) * plan_.worker_bytes;
  StepScratch w;
  w.silhouette = b;
  b += up(px);
  float* fl[4];
  for (float*& q : fl) {
    q = reinterpret_cast<float*>(b);
    b += up(px * sizeof(float));
  }
  w.depth = fl[0];
  w.sdf = fl[1];
  w.residual = fl[2];
  w.residual_sort = fl[3];
  w.sdf_scratch = b;
  w.sdf_scratch_bytes = k::sdf_scratch_bytes(model_->input, model_->input);
  return w;
}

// Step `step`'s candidate: drawn by the proposal, with its density.
void Estimator::draw(int step, Candidate* c) const {
  *c = Candidate{};
  c->step = step;
  const ProposalContext ctx{&frame_.density, order_, point_r_, seed_};
  propose(proposal_, ctx, step, c->r_crop);
  c->log_lik = log_lik_at(c->r_crop);
}

// ln p(r), paper eq. 3 (NaN -> -inf); a regression head has no density
// (constant 0).
float Estimator::log_lik_at(const float r[3]) const {
  const float l = model_->head == HeadType::kMdn ? log_density(frame_.density, r) : 0.0f;
  return l == l ? l : kNegInf;
}

// Renders the candidate in one worker's scratch and adds the verifier's
// terms to its ln posterior (reads only the frame, so workers may run it at
// once); a candidate that cannot be rendered gets e_R = inf and ln
// posterior -inf.
void Estimator::score(Candidate* c, int worker) {
  const Verifier& v = verifier_;
  c->e_r = -1.0f;
  c->log_post = v.prior_only ? 0.0f : c->log_lik;
  if (!v.renders || frame_.shape == nullptr || frame_.shape->occupied == 0) return;
  c->scored = true;
  const int crop = model_->input;
  float R[9];
  k::so3_exp(c->r_crop, R);
  const CropCamera& cam = frame_.camera;
  const StepScratch w = step_scratch(worker);
  RenderTargets t;
  t.silhouette = w.silhouette;
  t.depth = v.needs_depth || cam.perspective ? w.depth : nullptr;
  t.sdf = v.needs_sdf ? w.sdf : nullptr;
  t.scratch = w.sdf_scratch;
  t.scratch_bytes = w.sdf_scratch_bytes;
  ScoreInput in;
  if (!ok(render_candidate(*frame_.shape, R, cam, t, &in.fit))) {
    c->e_r = __builtin_inff();
    c->log_post = kNegInf;
    return;
  }
  // The depth term normalises the pixels it reads itself (the same bits as
  // normalize_candidate_depth over the whole crop, for fewer divisions).
  if (v.needs_depth) in.depth_near = k::render_near_depth(t.silhouette, t.depth, crop * crop);
  in.px = crop * crop;
  in.in_mask = frame_.crop_mask;
  in.in_depth = frame_.crop_depth;
  in.in_sdf = frame_.crop_sdf;
  in.silhouette = t.silhouette;
  in.depth = t.depth;
  in.sdf = t.sdf;
  in.scratch[0] = w.residual;
  in.scratch[1] = w.residual_sort;
  verify(v, in, c);
  if (!(c->log_post == c->log_post)) c->log_post = kNegInf;
}

// A drawn (and scored or pruned) candidate joins the state, in step order.
void Estimator::commit(const Candidate& c) {
  insert_top(c);
  // Paper eq. 9: the MLE is the sample with the highest mixture density.
  if (mle_.step < 0 || c.log_lik > mle_.log_lik) mle_ = c;
  ++steps_;
  // A caller's known shape needs no completing: the phase does not run
  // (docs/runtime.md, "Shape completion").
  if (steps_ == budget_) after_sampling();
  publish();
}

// After the budget's sampling steps: the selection phase with a shape
// library, else the completion (not for a caller's known shape), then the
// refinement.
void Estimator::after_sampling() {
  if (select_n_ > 0 && n_top_ > 0) {
    begin_select();
    return;
  }
  if (completion_.enabled && !known_) begin_completion();
  if (!completion_pending()) begin_refine();
}

// Exact pruning: a candidate whose ln posterior cannot beat the k-th best
// whatever its render (its start plus the verifier's max_score is not above
// it, with a margin for the last-bit rounding of log_f32) would not enter
// the top k, so it is not rendered. A candidate about to become the MLE is
// always scored, so the MLE candidate keeps its e_R and ln posterior. Same
// top k, MAP and MLE bits as scoring every candidate.
bool Estimator::prunable(const Candidate& c) const {
  const Verifier& v = verifier_;
  if (!opt_.prune || !v.renders || n_top_ < opt_.top_k) return false;
  if (mle_.step < 0 || c.log_lik > mle_.log_lik) return false;
  const float start = v.prior_only ? 0.0f : c.log_lik;
  const float bound = start + v.max_score;
  const float kth = top_[n_top_ - 1].log_post;
  return bound < kth - 1e-3f * (1.0f + __builtin_fabsf(kth));
}

void Estimator::insert_top(const Candidate& c) {
  if (!(c.log_post > kNegInf)) return;  // not scored: never an answer
  const int cap = opt_.top_k;
  if (n_top_ == cap && !better(c.log_post, top_[n_top_ - 1].log_post)) return;
  if (opt_.top_k_separation_deg > 0.0f && !separate_top(c)) return;
  int j = n_top_ < cap ? n_top_++ : cap - 1;
  // Strictly better moves up, so an earlier step wins ties.
  while (j > 0 && better(c.log_post, top_[j - 1].log_post)) {
    top_[j] = top_[j - 1];
    --j;
  }
  top_[j] = c;
}

// Options::top_k_separation_deg: false when a kept candidate within the
// angle scores at least as well as c (an earlier step wins ties); otherwise
// drops the kept ones within the angle (all worse) and returns true. Every
// entry is better than the one below it, so the best sample always stays.
bool Estimator::separate_top(const Candidate& c) {
  float Rc[9];
  k::so3_exp(c.r_crop, Rc);
  bool near[kMaxTopK] = {};
  for (int i = 0; i < n_top_; ++i) {
    float Ri[9];
    k::so3_exp(top_[i].r_crop, Ri);
    float tr = 0.0f;
    for (int j = 0; j < 9; ++j) tr += Rc[j] * Ri[j];
    if (!(tr > separation_trace_)) continue;
    if (!better(c.log_post, top_[i].log_post)) return false;
    near[i] = true;
  }
  int n = 0;
  for (int i = 0; i < n_top_; ++i)
    if (!near[i]) top_[n++] = top_[i];
  n_top_ = n;
  return true;
}

// The result after a step: a pose only from a scored candidate, and only one
// that is finite and a rotation.
void Estimator::publish() {
  result_.steps_done = steps_;
  result_.steps_pruned = pruned_;
  result_.n_top = n_top_;
  for (int i = 0; i < n_top_; ++i) result_.top[i] = top_[i];
  if (n_top_ > 0) pose_from_crop(frame_.adapter.ray_R, top_[0].r_crop, &result_.map);
  if (mle_.step >= 0) {
    result_.mle_candidate = mle_;
    pose_from_crop(frame_.adapter.ray_R, mle_.r_crop, &result_.mle);
  }
  const bool has_pose = n_top_ > 0 && valid_pose(result_.map) && valid_pose(result_.mle);
  result_.status = has_pose ? Status::kOk : Status::kNoCandidate;
}

// Shape completion (Options::completion): a phase of its own after the last
// sampling step, one top candidate per step() (its fit residual), in the
// nearest-pose chain of completion_order; the last one re-ranks the top k.
// The result keeps the posterior's order until the phase is done.
CompletionInput Estimator::completion_input() {
  const ModelDesc& m = *model_;
  CompletionInput in;
  in.size = m.input;
  in.in_depth = frame_.net_depth;
  in.in_mask = frame_.net_mask;
  in.classes = buf<uint8_t>(kBufCompleteClasses);
  in.shape = frame_.shape;
  in.margin = m.adapter_margin;
  in.model = model_;
  in.gram = buf<void>(kBufCompleteGram);
  in.prior = frame_.head;
  in.silhouette = buf<uint8_t>(kBufSilhouette);
  in.depth = buf<float>(kBufCandDepth);
  in.align_scratch = buf<float>(kBufResidualSort);
  const std::size_t blocks = std::size_t(m.grid / 2) * (m.grid / 2) * (m.grid / 2);
  uint8_t* labels = buf<uint8_t>(kBufCompleteLabels);
  in.n_occ = labels;
  in.n_free = labels + blocks;
  float* solve = buf<float>(kBufCompleteSolve);
  const std::size_t state_floats = k::complete_state_floats(m.shape_dim);
  completion_state_.sums = solve;
  completion_state_.n_occ = labels + 2 * blocks;
  completion_state_.n_free = labels + 3 * blocks;
  in.state = &completion_state_;
  in.solve_scratch = solve + state_floats;
  in.solve_floats = plan_.bytes(kBufCompleteSolve) / sizeof(float) - state_floats;
  return in;
}

void Estimator::begin_completion() {
  completing_ = -1;
  if (frame_.shape == nullptr || frame_.shape->occupied == 0 || n_top_ == 0) return;
  completion_state_ = k::CompleteState{};
  k::complete_pixel_classes(frame_.net_mask, model_->input, buf<uint8_t>(kBufCompleteClasses));
  completion_order(top_, n_top_, completion_order_);
  completing_ = 0;
}

void Estimator::complete_next(Candidate* done) {
  const CompletionInput in = completion_input();
  Candidate& c = top_[completion_order_[completing_]];
  float R[9];
  k::so3_exp(c.r_crop, R);
  float* coeff = buf<float>(kBufCompleteCoeff) + std::size_t(completing_) * model_->shape_dim;
  completed_step_[completing_] = c.step;
  c.completion = completion_residual(completion_, in, R, coeff);
  if (done != nullptr) *done = c;
  result_.completion_steps = ++completing_;
  if (completing_ == n_top_) {
    completion_rerank(completion_, top_, n_top_);
    if (refine_.steps > 0 && refine_.completed) use_completed_shape();
    publish();
    begin_refine();
  }
}

// Options::refine_completed: the MAP's completed coefficients decoded into
// the verifier's grid, and the MAP re-scored with it (so that the moves
// compare with a score of the same shape). A failed solve or an empty
// decode keeps the network's shape.
void Estimator::use_completed_shape() {
  const ModelDesc& m = *model_;
  Candidate& c = top_[0];
  if (!(c.completion >= 0.0f) || !finite(c.completion)) return;  // its solve failed
  int row = -1;
  for (int i = 0; i < n_top_; ++i)
    if (completed_step_[i] == c.step) row = i;
  if (row < 0) return;
  float* occ = buf<float>(kBufCompletedOccupancy);
  decode_shape(m, buf<float>(kBufCompleteCoeff) + std::size_t(row) * m.shape_dim, occ, nullptr);
  const int nvox = m.grid * m.grid * m.grid;
  int n = 0;
  for (int i = 0; i < nvox; ++i) n += occ[i] > m.shape_threshold ? 1 : 0;
  if (n == 0) return;
  if (!ok(k::voxel_grid_build_f32(occ, m.grid, m.shape_threshold, buf<k::VoxelGrid>(kBufGrid)))) return;
  const float residual = c.completion;
  score(&c, 0);
  c.completion = residual;
  completion_penalise(completion_, &c);
}

// Local refinement (Options::refine_steps): after the sampling steps and the
// completion phase, one compass move of the MAP per step (refine.cpp). A
// move that scores a higher ln posterior replaces top[0]; it inherits the
// completion residual of the pose it was moved from (and, with a
// completion weight, that residual's penalty), so the comparison stays the
// one the completion ranked by.
void Estimator::begin_refine() {
  refining_ = refine_.steps > 0 && n_top_ > 0;
  if (refining_) refine_reset(refine_, &refine_state_);
}

void Estimator::refine_next(Candidate* done) {
  const Candidate& best = top_[0];
  Candidate c{};
  refine_move(refine_state_, best.r_crop, c.r_crop);
  c.step = budget_ + refine_state_.done;
  c.log_lik = log_lik_at(c.r_crop);
  score(&c, 0);
  c.completion = best.completion;
  completion_penalise(completion_, &c);
  const bool gained = better(c.log_post, best.log_post);
  if (gained) top_[0] = c;
  refine_update(&refine_state_, gained);
  result_.refine_steps = refine_state_.done;
  publish();
  if (done != nullptr) *done = c;
}

// Shape retrieval (Options::retrieval_candidates, shape_library.h): one
// exemplar per step, in the order of its IoU with the decoded shape; each
// renders the top k with it and keeps the best ln posterior. The last one
// makes the best exemplar the verifier's shape (strictly higher wins, so the
// higher-IoU exemplar on ties) and re-sorts the top k by the scores it gave
// them (the MLE stays the best-density sample, with the score it was drawn
// with). The frame then goes on as with a known shape: no completion, the
// refinement against the exemplar. Until then result() keeps the decoded
// shape's scores.
void Estimator::begin_select() {
  selecting_ = 0;
  select_best_ = -1;
  select_best_lp_ = kNegInf;
}

void Estimator::select_next(Candidate* done) {
  k::VoxelGrid* grid = buf<k::VoxelGrid>(kBufGrid);
  const int t = selecting_;
  Candidate best{};
  best.log_post = kNegInf;
  if (ok(exemplar_grid(*select_lib_, select_idx_[t], grid))) {
    for (int i = 0; i < n_top_; ++i) {
      Candidate& c = select_scored_[i];
      c = top_[i];
      score(&c, 0);
      if (better(c.log_post, best.log_post)) best = c;
    }
  }
  if (better(best.log_post, select_best_lp_)) {
    select_best_lp_ = best.log_post;
    select_best_ = t;
    for (int i = 0; i < n_top_; ++i) select_best_top_[i] = select_scored_[i];
  }
  result_.retrieval_steps = ++selecting_;
  if (done != nullptr) *done = best;
  if (selecting_ == select_n_) finish_select();
}

void Estimator::finish_select() {
  k::VoxelGrid* grid = buf<k::VoxelGrid>(kBufGrid);
  // The grid holds the last exemplar tried; the best one's scores are kept.
  const bool last = select_best_ == select_n_ - 1;
  if (select_best_ >= 0 && (last || ok(exemplar_grid(*select_lib_, select_idx_[select_best_], grid)))) {
    result_.exemplar = select_idx_[select_best_];
    result_.exemplar_iou = select_iou_[select_best_];
    for (int i = 0; i < n_top_; ++i) top_[i] = select_best_top_[i];
    detail::sort_desc_stable(top_, n_top_, [](const Candidate& c) { return c.log_post; });  // ties: earlier rank
    // A candidate the exemplar cannot render is no answer (as in insert_top).
    while (n_top_ > 1 && !(top_[n_top_ - 1].log_post > kNegInf)) --n_top_;
    publish();
    begin_refine();
    return;
  }
  // No exemplar rendered any candidate: the decoded shape's ranking stays,
  // and no move runs (the grid no longer holds the shape it was scored with).
  publish();
}

Status Estimator::set_shape_library(const ShapeLibrary* library) {
  if (!ready_) return fail(Status::kNotReady, "set_shape_library: init has not succeeded");
  if (library != nullptr) {
    const char* why = nullptr;
    const Status s = validate_shape_library(library, *model_, &why);
    if (!ok(s)) return fail(s, why);
  }
  library_ = library;
  return Status::kOk;
}

Status Estimator::step(Candidate* drawn) {
  if (!begun_) return fail(Status::kNotReady, "step: begin() has not succeeded");
  if (steps_ >= budget_) {
    if (select_pending()) {
      select_next(drawn);
      return Status::kOk;
    }
    if (completion_pending()) {
      complete_next(drawn);
      return Status::kOk;
    }
    if (!refine_pending()) return Status::kBudgetExhausted;
    refine_next(drawn);
    return Status::kOk;
  }
  Candidate c;
  draw(steps_, &c);
  if (prunable(c)) {
    c.e_r = -1.0f;
    c.log_post = kNegInf;
    ++pruned_;
  } else {
    score(&c, 0);
  }
  commit(c);
  if (drawn != nullptr) *drawn = c;
  return Status::kOk;
}

// Parallel steps: up to `workers` candidates at a time. Each is drawn and
// its pruning decided against the state before the batch (a candidate
// prunable then is prunable later, since the k-th best only rises; one the
// serial loop would prune may be scored here, which changes no answer), the
// batch is scored through the caller's parallel_for, one worker's scratch
// each, and committed in step order: the same top k, MAP and MLE bits as
// step() by step(). The clock is read before every batch.
namespace {
struct ScoreJob {
  Estimator* est;
  Candidate* batch;
  const bool* skip;
};
}  // namespace

void Estimator::score_task(void* job, int index, int worker) {
  ScoreJob* j = static_cast<ScoreJob*>(job);
  if (!j->skip[index]) j->est->score(&j->batch[index], worker);
}

Status Estimator::run_parallel(ClockFn clock, void* clock_ctx, uint64_t deadline_ns) {
  Candidate* batch = batch_;  // members, not on the stack (the stack bound)
  bool* skip = batch_skip_;
  while (steps_ < budget_) {
    if (clock != nullptr && clock(clock_ctx) >= deadline_ns) {
      if (steps_ > 0 && result_.status == Status::kOk) result_.status = Status::kDeadline;
      return Status::kDeadline;
    }
    const int n = budget_ - steps_ < opt_.workers ? budget_ - steps_ : opt_.workers;
    const int first = steps_;
    for (int i = 0; i < n; ++i) {
      draw(first + i, &batch[i]);
      skip[i] = prunable(batch[i]);
      if (skip[i]) {
        batch[i].e_r = -1.0f;
        batch[i].log_post = kNegInf;
      }
    }
    ScoreJob job{this, batch, skip};
    opt_.parallel_for(opt_.parallel_ctx, n, &Estimator::score_task, &job);
    for (int i = 0; i < n; ++i) {
      pruned_ += skip[i] ? 1 : 0;
      commit(batch[i]);
    }
  }
  return Status::kOk;
}

Status Estimator::run(ClockFn clock, void* clock_ctx, uint64_t deadline_ns) {
  if (!begun_) return fail(Status::kNotReady, "run: begin() has not succeeded");
  if (opt_.workers > 1 && steps_ < budget_) {
    const Status s = run_parallel(clock, clock_ctx, deadline_ns);
    if (s == Status::kDeadline) return s;
  }
  while (steps_ < budget_ || select_pending() || completion_pending() || refine_pending()) {
    if (clock != nullptr && clock(clock_ctx) >= deadline_ns) {
      if (steps_ > 0 && result_.status == Status::kOk) result_.status = Status::kDeadline;
      return Status::kDeadline;
    }
    Status s = step();
    if (!ok(s)) return s;
  }
  // The budget is spent; kOk only with a pose.
  return result_.status == Status::kOk ? Status::kOk : result_.status;
}

Status Estimator::estimate(const View& view, const Budget& budget, uint64_t seed, Result* out) {
  if (out == nullptr)
    return fail_begin(Status::kInvalidArgument, "estimate: result pointer is null");
  Status s = begin(view, seed, budget.steps);
  if (ok(s)) s = run(budget.clock, budget.clock_ctx, budget.deadline_ns);
  *out = result_;
  if (!ok(s) && s != Status::kDeadline) out->status = s;
  return s;
}

}  // namespace hbeo
