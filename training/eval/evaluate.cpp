#include "evaluate.h"

#include <algorithm>
#include <array>
#include <ctime>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <set>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"
#include "hbeo/renderer.h"
#include "pipeline.h"
#include "render.h"
#include "voxelize.h"

namespace hbeo::eval {

namespace k = hbeo::kernels;

const char* curve_name(int c) {
  static const char* n[kNumCurves] = {"posterior_map", "posterior_mle",   "likelihood",
                                      "means_first",   "depth_residual",  "mdn_oracle",
                                      "uniform_sdf",   "uniform_oracle",  "known_shape",
                                      "perspective",   "sdf_weight",      "mirror_tta",
                                      "mirror_depth",  "known_mirror_depth", "known_perspective",
                                      "mirror_depth_perspective", "completion", "mirror_depth_completion",
                                      "default", "known_default", "rectify", "rectify_oracle"};
  return c >= 0 && c < kNumCurves ? n[c] : "?";
}

const char* pred_name(int p) {
  static const char* n[kNumPred] = {"hbeo_regression", "likelihood", "posterior", "means_first",
                                    "depth_residual", "known_shape", "perspective", "mirror_tta"};
  return p >= 0 && p < kNumPred ? n[p] : "?";
}

namespace {

uint64_t mix(uint64_t seed, uint64_t a, uint64_t b, uint64_t c) {
  data::SplitMix s{seed ^ (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full) ^
                   (c * 0x165667B19E3779F9ull)};
  return s.next();
}

// CPU time of this thread: on a shared machine wall time also counts the
// time other processes held the core; one estimate runs on one thread.
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

void crop_pose(const float ray_R[9], const float r_crop[3], float R[9]) {
  float Rc[9];
  k::so3_exp(r_crop, Rc);
  k::so3_mul(ray_R, Rc, R);
}

}  // namespace

struct Evaluator::Slot {
  Estimator est;
  void* arena = nullptr;
  Options opt;
  const ModelDesc* model = nullptr;
  ~Slot() { std::free(arena); }
};

namespace {

enum SlotId { kSPost = 0, kSLik, kSMeansFirst, kSDepth, kSUniform, kSMdnPoint, kSRegPoint, kSKnown,
              kSPersp, kSSdfWeight, kSMirror, kSMirrorDepth, kSKnownFull, kSMdnPointMirror,
              kSKnownPersp, kSMirrorDepthPersp, kSCompletion, kSMirrorDepthCompletion, kSDefault,
              kSKnownDefault, kSRectify, kNumSlots };

// The paper's posterior with test-time mirroring and the depth residual.
Options mirror_depth() {
  Options o = Options::paper();
  o.mirror_tta = true;
  o.depth_residual = true;
  return o;
}

// Each row's estimator options: a preset (options.h), and what the row varies.
Options slot_options(int id, const EvalOptions& e) {
  Options o = Options::paper();
  switch (id) {
    case kSLik: o.mode = Mode::kLikelihood; break;
    case kSMeansFirst: o.means_first = true; break;
    case kSDepth: o.depth_residual = true; break;
    case kSMirrorDepth:
    case kSKnownFull: o = mirror_depth(); break;
    case kSUniform: o.mode = Mode::kUniformSdf; break;
    case kSMdnPoint:
    case kSRegPoint: o.mode = Mode::kPointEstimate; break;
    case kSMdnPointMirror: o.mode = Mode::kPointEstimate; o.mirror_tta = true; break;
    case kSPersp:
    case kSKnownPersp: o.perspective = true; break;
    case kSMirrorDepthPersp: o = mirror_depth(); o.perspective = true; break;
    case kSRectify: o.rectify = true; break;
    case kSSdfWeight: o.sdf_weight = e.sdf_weight; break;
    case kSMirror: o.mirror_tta = true; break;
    case kSCompletion: o.completion = true; break;
    case kSMirrorDepthCompletion: o = mirror_depth(); o.completion = true; break;
    case kSDefault:
    case kSKnownDefault: o = Options(); break;
    default: break;  // kSPost, kSKnown: the paper's posterior
  }
  o.depth_residual_weight = e.depth_residual_weight;
  o.depth_residual_clip = e.depth_residual_clip;
  // Every class is measured; the default run records which views a user's
  // Options() would answer with kPoseUnsupported (ViewRecord::pred_no_pose).
  o.pose_classes_only = false;
  // The default rows keep Options()'s top k (completion re-ranks it); the
  // completion ablations re-rank the top 16; the others keep only the MAP.
  if (id != kSDefault && id != kSKnownDefault)
    o.top_k = id == kSCompletion || id == kSMirrorDepthCompletion ? 16 : 1;
  else {
    o.top_k = e.default_top_k;
    o.rectify = e.default_rectify;
    o.perspective = e.default_perspective;
    o.completion_weight = e.default_completion_weight;
    o.depth_residual_weight = e.default_depth_residual_weight;
    o.refine_steps = e.default_refine_steps;
    o.refine_step_deg = e.default_refine_step_deg;
    o.refine_completed = e.default_refine_completed;
    o.retrieval_candidates = e.default_retrieval_candidates;
    o.top_k_separation_deg = e.default_top_k_separation_deg;
  }
  return o;
}

}  // namespace

// One anytime run of a view: which slot, and which curves and prediction it fills.
struct AnytimeRun {
  int slot, map_curve, mle_curve, oracle_curve, pred;
  bool figure;     // a candidate for the paper's figure 2
  bool known;      // verifies against the object's own voxels
  bool sensor_only;
};

namespace {

constexpr AnytimeRun kAnytimeRuns[] = {
    {kSPost, kPosteriorMap, kPosteriorMle, kMdnOracle, kPredPosterior, true, false, false},
    {kSLik, -1, kLikelihood, -1, kPredLikelihood, false, false, false},
    {kSMeansFirst, kMeansFirstMap, -1, -1, kPredMeansFirst, false, false, false},
    {kSDepth, kDepthResidualMap, -1, -1, kPredDepthResidual, false, false, false},
    {kSUniform, kUniformSdf, -1, kUniformOracle, -1, false, false, false},
    {kSKnown, kKnownShapeMap, -1, -1, kPredKnownShape, false, true, false},
    // On the orthographic track the perspective verifier is the posterior.
    {kSPersp, kPerspectiveMap, -1, -1, kPredPerspective, false, false, true},
    {kSSdfWeight, kSdfWeightMap, -1, -1, -1, false, false, false},
    {kSMirror, kMirrorTtaMap, -1, -1, kPredMirrorTta, false, false, false},
    {kSMirrorDepth, kMirrorDepthMap, -1, -1, -1, false, false, false},
    {kSKnownFull, kKnownFullMap, -1, -1, -1, false, true, false},
    {kSKnownPersp, kKnownPerspMap, -1, -1, -1, false, true, true},
    {kSMirrorDepthPersp, kMirrorDepthPerspMap, -1, -1, -1, false, false, true},
    {kSCompletion, kCompletionMap, -1, -1, -1, false, false, false},
    {kSMirrorDepthCompletion, kMirrorDepthCompletionMap, -1, -1, -1, false, false, false},
    {kSDefault, kDefaultMap, -1, -1, -1, false, false, false},
    {kSKnownDefault, kKnownDefaultMap, -1, -1, -1, false, true, false},
    // On the orthographic track there is nothing to rectify.
    {kSRectify, kRectifyMap, -1, kRectifyOracle, -1, false, false, true},
};

}  // namespace

Evaluator::Evaluator(const ModelDesc* mdn, const ModelDesc* reg, const EvalOptions& o)
    : mdn_(mdn), reg_(reg), o_(o) {}

Evaluator::~Evaluator() {
  for (Slot* s : slots_) delete s;
}

bool Evaluator::init(std::string* error) {
  if (mdn_ == nullptr || mdn_->head != HeadType::kMdn) {
    *error = "the --model must have an mdn head";
    return false;
  }
  if (reg_ != nullptr && reg_->head != HeadType::kRegression) {
    *error = "the --baseline must have a regression head";
    return false;
  }
  if (o_.steps < 1 || o_.steps > 100000) {
    *error = "steps must be in 1..100000";
    return false;
  }
  for (int i = 0; i < kNumSlots; ++i) {
    Slot* s = new Slot;
    slots_.push_back(s);
    s->model = i == kSRegPoint ? reg_ : mdn_;
    s->opt = slot_options(i, o_);
    if (s->model == nullptr) continue;
    const std::size_t bytes = (arena_bytes(*s->model) + 63) / 64 * 64;
    s->arena = std::aligned_alloc(64, bytes);
    Status st = s->est.init(s->arena, bytes, s->model, s->opt);
    if (ok(st) && i == kSDefault && o_.default_library != nullptr) st = s->est.set_shape_library(o_.default_library);
    if (!ok(st)) {
      *error = std::string("estimator init: ") + s->est.message();
      return false;
    }
  }
  return true;
}

void Evaluator::mark_failed(const Slot* s, ViewRecord* r) {
  if (r->ok) r->error = s->est.message();
  r->ok = false;
}

void Evaluator::run_point(Slot* s, const View& v, ViewRecord* r, double* err, double* sym_err,
                          double* t, int pred) {
  if (s->model == nullptr) return;
  Result res;
  const double t0 = cpu_now();
  const Status st = s->est.estimate(v, Budget{1}, r->seed, &res);
  *t = cpu_now() - t0;
  if (!ok(st)) return mark_failed(s, r);
  *err = k::so3_geodesic_deg(res.map.R, r->R_true);
  *sym_err = r->sym.group == SymGroup::kNone
                 ? *err
                 : std::min(*err, sym_geodesic_deg(res.map.R, r->R_true, r->sym.group));
  if (pred >= 0) {
    r->pred[pred] = view_angles_from_rotation(res.map.R);
    r->has_pred[pred] = true;
  }
}

// One anytime run: the best-so-far after every step is the N-sample answer.
void Evaluator::run_anytime(const AnytimeRun& run, const View& v, ViewRecord* r,
                            std::vector<int>* post_mle_step) {
  Slot* s = slots_[run.slot];
  const k::VoxelGrid* known = run.known ? known_ : nullptr;
  if (run.known && known == nullptr) return;  // no voxels for this object
  if (run.sensor_only && r->track != "sensor") return;
  const float* Rt = r->R_true;
  const int N = o_.steps;
  for (int c : {run.map_curve, run.mle_curve, run.oracle_curve})
    if (c >= 0) {
      r->curve[c].assign(size_t(N), -1.0f);
      r->sym_curve[c].assign(size_t(N), -1.0f);
      r->time[c].assign(size_t(N), -1.0f);
    }
  const double t0 = cpu_now();
  Status st = s->est.begin(v, r->seed, N, known);
  double t = cpu_now() - t0;
  if (!ok(st)) return mark_failed(s, r);
  if (run.slot == kSDefault) {
    const int c = s->est.result().class_id;
    r->pred_cls = s->model->class_names[c];
    r->pred_no_pose = (s->model->no_pose_classes >> c) & 1u;

  }
  float best_oracle = 1e9f, best_sym_oracle = 1e9f, worst = -1.0f, worst_r[3] = {0, 0, 0};
  const SymGroup G = r->sym.group;
  // The symmetry-aware error of a pose whose plain error is e (never above e).
  auto sym_err = [&](const float R[9], float e) {
    return G == SymGroup::kNone ? e : std::min(e, float(sym_geodesic_deg(R, Rt, G)));
  };
  for (int i = 0; i < N; ++i) {
    Candidate drawn;
    const double a = cpu_now();
    st = s->est.step(&drawn);
    // After the last sampling step come the completion phase
    // (Options::completion, one step per top candidate; not with a known
    // shape) and the refinement (Options::refine_steps): N's answer is after
    // both, when a step ends the budget.
    while (ok(st) && i == N - 1) {
      st = s->est.step();
      if (st == Status::kBudgetExhausted) {
        st = Status::kOk;
        break;
      }
    }
    t += cpu_now() - a;
    if (!ok(st)) return mark_failed(s, r);
    const Result& res = s->est.result();
    if (run.map_curve >= 0) {
      const float e = k::so3_geodesic_deg(res.map.R, Rt);
      r->curve[run.map_curve][i] = e;
      r->sym_curve[run.map_curve][i] = sym_err(res.map.R, e);
      r->time[run.map_curve][i] = float(t);
    }
    if (run.mle_curve >= 0) {
      const float e = k::so3_geodesic_deg(res.mle.R, Rt);
      r->curve[run.mle_curve][i] = e;
      r->sym_curve[run.mle_curve][i] = sym_err(res.mle.R, e);
      r->time[run.mle_curve][i] = float(t);
      if (s->opt.mode == Mode::kPosterior) (*post_mle_step)[i] = res.mle_candidate.step;
      if (s->opt.mode == Mode::kLikelihood && (*post_mle_step)[i] >= 0 &&
          (*post_mle_step)[i] != res.mle_candidate.step)
        ++r->mle_mismatch;
    }
    if (run.oracle_curve >= 0 || run.figure) {
      float Rc[9];
      crop_pose(res.ray_R, drawn.r_crop, Rc);
      const float e = k::so3_geodesic_deg(Rc, Rt);
      best_oracle = std::min(best_oracle, e);
      if (run.oracle_curve >= 0) best_sym_oracle = std::min(best_sym_oracle, sym_err(Rc, e));
      if (e > worst) {
        worst = e;
        std::memcpy(worst_r, drawn.r_crop, sizeof worst_r);
      }
      if (run.oracle_curve >= 0) {
        r->curve[run.oracle_curve][i] = best_oracle;
        r->sym_curve[run.oracle_curve][i] = best_sym_oracle;
        r->time[run.oracle_curve][i] = float(t);
      }
    }
  }
  const Result& res = s->est.result();
  if (run.slot == kSDefault && res.exemplar >= 0 && o_.default_library_names != nullptr &&
      size_t(res.exemplar) < o_.default_library_names->size()) {
    r->exemplar = (*o_.default_library_names)[size_t(res.exemplar)];
    r->exemplar_iou = res.exemplar_iou;
  }
  if (run.pred >= 0) {
    const bool mle_only = run.mle_curve >= 0 && run.map_curve < 0;
    r->pred[run.pred] = view_angles_from_rotation(mle_only ? res.mle.R : res.map.R);
    r->has_pred[run.pred] = true;
  }
  // Figure 2 wants a clear contrast: the best MAP so far next to a sample
  // at least 45 degrees worse (any model, even an untrained one, gives one).
  if (run.figure && r->track == "ortho") {
    const float good = r->curve[run.map_curve][N - 1];
    if (worst - good > 45.0f && (!fig_.valid || good < fig_.good_err))
      keep_figure(*s, *r, good, worst, worst_r);
  }
}

// The paper's figure 2 for this view: the input crop and its SDF as the
// estimator saw them, the MAP and the worst sample through the estimator's
// own renderer (renderer.h). Built aside and kept only when complete, so a
// failed build leaves the previous example in place.
void Evaluator::keep_figure(const Slot& s, const ViewRecord& r, float good, float worst,
                            const float worst_r[3]) {
  const ModelDesc& m = *s.model;
  const int c = m.input, px = c * c;
  FigureExample f;
  f.object = r.object;
  f.cls = r.cls;
  f.object_index = r.object_index;
  f.view = r.view;
  f.crop = c;
  f.good_err = good;
  f.poor_err = worst;
  for (int j = 0; j < 3; ++j) {
    f.depth[j].assign(size_t(px), 0.0f);
    f.sdf[j].assign(size_t(px), 0.0f);
    f.mask[j].assign(size_t(px), 0);
  }
  const FrameState& fr = s.est.frame();
  std::memcpy(f.depth[0].data(), fr.crop_depth, sizeof(float) * size_t(px));
  std::memcpy(f.mask[0].data(), fr.crop_mask, size_t(px));
  std::memcpy(f.sdf[0].data(), fr.crop_sdf, sizeof(float) * size_t(px));
  std::vector<uint8_t> scratch(render_scratch_bytes(c));
  const float* rc[2] = {s.est.result().top[0].r_crop, worst_r};
  for (int j = 1; j < 3; ++j) {
    float R[9];
    k::so3_exp(rc[j - 1], R);
    RenderTargets t{f.mask[j].data(), f.depth[j].data(), f.sdf[j].data(), scratch.data(),
                    scratch.size()};
    k::OrthoFit fit{};
    if (!ok(render_candidate(*fr.shape, R, fr.camera, t, &fit))) return;
    normalize_candidate_depth(f.mask[j].data(), f.depth[j].data(), c, fit.side,
                              m.adapter_background, f.depth[j].data());
  }
  f.valid = true;
  fig_ = std::move(f);
}

void Evaluator::run_view(const View& v, ViewRecord* r) {
  r->ok = true;
  run_point(slots_[kSRegPoint], v, r, &r->err_regression, &r->sym_err_regression,
            &r->time_regression, kPredRegression);
  run_point(slots_[kSMdnPoint], v, r, &r->err_mdn_mean, &r->sym_err_mdn_mean, &r->time_mdn_mean, -1);
  run_point(slots_[kSMdnPointMirror], v, r, &r->err_mdn_mean_mirror, &r->sym_err_mdn_mean_mirror,
            &r->time_mdn_mean_mirror, -1);
  std::vector<int> post_mle_step(size_t(o_.steps), -1);
  for (const AnytimeRun& run : kAnytimeRuns) run_anytime(run, v, r, &post_mle_step);
}

// Every view of one track: view i of object oi is drawn from its own seed;
// a view that draw() rejects is redrawn, a bounded number of times.
void Evaluator::view_loop(const char* track, uint64_t salt, int oi, const EvalObject& obj,
                          const ViewDraw& draw, std::vector<ViewRecord>* out) {
  for (int i = 0; i < o_.views_per_object; ++i) {
    ViewRecord r;
    r.object = obj.name;
    r.cls = obj.cls;
    r.track = track;
    r.object_index = oi;
    r.view = i;
    r.sym = sym_;
    r.seed = mix(o_.seed, 0xE5A1ull + (track[0] == 's'), uint64_t(oi), uint64_t(i));
    data::SplitMix rng{mix(o_.seed, salt, uint64_t(oi), uint64_t(i))};
    for (int attempt = 0; attempt < 20; ++attempt) {
      View v;
      const data::ViewAngles a = data::sample_view(&rng);
      const auto R = data::view_rotation(a);
      if (!draw(R, &rng, &r, &v)) continue;
      for (int j = 0; j < 9; ++j) r.R_true[j] = float(R[j]);
      r.truth = view_angles_from_rotation(R.data());
      r.error.clear();
      run_view(v, &r);
      break;
    }
    out->push_back(std::move(r));
    if (on_view) on_view(on_view_ctx);
  }
}

bool Evaluator::evaluate_object(const EvalObject& obj, int oi, std::vector<ViewRecord>* out,
                                std::string* error) {
  const ModelDesc& m = *mdn_;
  k::AdapterParams ap;
  ap.crop = m.input;
  ap.margin = m.adapter_margin;
  ap.background = m.adapter_background;
  std::vector<float> crop(size_t(m.input) * m.input);
  std::vector<uint8_t> cmask(crop.size());
  // The object's own voxels in the model's grid (the data pipeline's
  // voxelizer, as for the training targets): the known-shape rows.
  // The same voxels give the object's rotation symmetry (symmetry.h) for
  // the symmetry-aware errors.
  auto known = std::make_unique<k::VoxelGrid>();
  known_ = nullptr;
  sym_ = Symmetry{};
  {
    std::vector<uint8_t> occ;
    data::VoxelStats vs;
    std::string verr;
    if (data::voxelize_solid(obj.mesh, m.grid, &occ, &vs, &verr)) {
      sym_ = detect_symmetry(occ, m.grid);
      if (ok(k::voxel_grid_build_u8(occ.data(), m.grid, known.get())) && known->occupied > 0)
        known_ = known.get();
    }
  }
  if (o_.ortho) {
    data::OrthoRenderer ren;
    if (!ren.set_mesh(obj.mesh, error)) return false;
    const int res = o_.render_res;
    std::vector<float> depth(size_t(res) * res);
    std::vector<uint8_t> mask(depth.size());
    const k::Camera cam{float(res / o_.window), float(res / o_.window), 0.0f, 0.0f, 1};
    // As in the data pipeline: a silhouette the adapter rejects is redrawn.
    view_loop("ortho", 0x0B7Aull, oi, obj,
              [&](const std::array<double, 9>& R, data::SplitMix*, ViewRecord* r, View* v) {
                ren.render(R, res, o_.window, depth.data(), mask.data());
                v->image.width = v->image.height = res;
                v->image.depth_m = depth.data();
                v->image.mask = mask.data();
                v->camera = cam;
                k::AdapterInfo info;
                r->error = "20 draws gave no usable silhouette";
                return ok(k::adapt_view(v->image, cam, ap, crop.data(), cmask.data(), &info));
              },
              out);
  }
  if (o_.sensor) {
    const data::SensorParams& sp = o_.sensor_params;
    data::Mesh metric = obj.mesh;
    for (float& x : metric.v) x = float(x * obj.metric_scale);
    data::PinholeRenderer ren;
    if (!ren.set_mesh(metric, error)) return false;
    data::SensorBuffers buf;
    buf.resize(sp);
    const k::Camera cam = data::sensor_camera(sp);
    view_loop("sensor", 0x5E25ull, oi, obj,
              [&](const std::array<double, 9>& R, data::SplitMix* rng, ViewRecord* r, View* v) {
                data::SensorView sv;
                k::AdapterInfo info;
                if (!data::sensor_view(sp, ren, metric, R.data(), 1.0, rng, r->seed, &buf, ap,
                                       crop.data(), cmask.data(), &info, &sv)) {
                  r->error = sv.reject;
                  return false;
                }
                v->image.width = sp.width;
                v->image.height = sp.height;
                v->image.depth_m = nullptr;
                v->image.depth_mm = buf.depth_mm.data();
                v->image.mask = buf.noisy_mask.data();
                v->camera = cam;
                r->distance_m = sv.placement.t[2];
                r->fill = sv.fill;
                r->off_centre = sv.placement.off_centre;
                return true;
              },
              out);
  }
  return true;
}

std::string manifest_dir(const std::string& manifest) {
  const size_t slash = manifest.find_last_of('/');
  return slash == std::string::npos ? "." : manifest.substr(0, slash);
}

bool load_object(const data::ManifestEntry& e, const std::string& cache, const std::string& base,
                 EvalObject* o, std::string* error) {
  o->name = e.name;
  o->cls = e.cls;
  o->source = e.source;
  o->family = e.family;
  float metric[3];
  double ext[3];
  if (!data::load_entry_mesh(e, cache, base, &o->mesh, metric, error) ||
      !data::normalize_canonical(&o->mesh, ext, error))
    return false;
  o->metric_scale = std::max({double(metric[0]), double(metric[1]), double(metric[2])});
  return true;
}

bool load_test_objects(const std::string& manifest, const std::string& cache, data::Split split,
                       const std::vector<std::string>& classes, std::vector<EvalObject>* out,
                       std::vector<std::string>* skipped, std::string* error) {
  std::vector<data::ManifestEntry> entries;
  if (!data::read_manifest(manifest, &entries, error)) return false;
  const std::string base = manifest_dir(manifest);
  const std::set<std::string> want(classes.begin(), classes.end());
  for (const auto& e : entries) {
    if (e.split != split) continue;
    if (!want.empty() && !want.count(e.cls)) continue;
    EvalObject o;
    std::string err;
    if (!load_object(e, cache, base, &o, &err)) {
      skipped->push_back(e.name + ": " + err);
      continue;
    }
    out->push_back(std::move(o));
  }
  return true;
}

}  // namespace hbeo::eval
