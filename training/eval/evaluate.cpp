#include "evaluate.h"

#include <algorithm>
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
                                      "mirror_depth",  "known_mirror_depth"};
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

enum SlotId { kSPost = 0, kSLik, kSMeansFirst, kSDepth, kSUniform, kSMdnPoint, kSRegPoint, kSKnown,
              kSPersp, kSSdfWeight, kSMirror, kSMirrorDepth, kSKnownFull, kSMdnPointMirror,
              kNumSlots };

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
    s->model = mdn_;
    s->opt.top_k = 1;
    switch (i) {
      case kSPost: s->opt.mode = Mode::kPosterior; break;
      case kSLik: s->opt.mode = Mode::kLikelihood; break;
      case kSMeansFirst: s->opt.mode = Mode::kPosterior; s->opt.means_first = true; break;
      case kSDepth:
      case kSMirrorDepth:
      case kSKnownFull:
        s->opt.mode = Mode::kPosterior;
        s->opt.mirror_tta = i == kSMirrorDepth || i == kSKnownFull;
        s->opt.depth_residual = true;
        s->opt.depth_residual_weight = o_.depth_residual_weight;
        s->opt.depth_residual_clip = o_.depth_residual_clip;
        break;
      case kSUniform: s->opt.mode = Mode::kUniformSdf; break;
      case kSMdnPoint: s->opt.mode = Mode::kPointEstimate; break;
      case kSMdnPointMirror: s->opt.mode = Mode::kPointEstimate; s->opt.mirror_tta = true; break;
      case kSRegPoint: s->opt.mode = Mode::kPointEstimate; s->model = reg_; break;
      case kSKnown: s->opt.mode = Mode::kPosterior; break;
      case kSPersp: s->opt.mode = Mode::kPosterior; s->opt.perspective = true; break;
      case kSSdfWeight:
        s->opt.mode = Mode::kPosterior;
        s->opt.sdf_weight = o_.sdf_weight;
        break;
      case kSMirror: s->opt.mode = Mode::kPosterior; s->opt.mirror_tta = true; break;
    }
    if (s->model == nullptr) continue;
    const std::size_t bytes = (arena_bytes(*s->model) + 63) / 64 * 64;
    s->arena = std::aligned_alloc(64, bytes);
    const Status st = s->est.init(s->arena, bytes, s->model, s->opt);
    if (!ok(st)) {
      *error = std::string("estimator init: ") + s->est.message();
      return false;
    }
  }
  return true;
}

void Evaluator::run_view(const View& v, ViewRecord* r) {
  const float* Rt = r->R_true;
  const int N = o_.steps;
  const uint64_t seed = r->seed;
  r->ok = true;
  auto fail = [&](const Slot* s) {
    if (r->ok) r->error = s->est.message();
    r->ok = false;
  };
  auto point = [&](Slot* s, double* err, double* t, Angles* pred, bool* has) {
    if (s->model == nullptr) return;
    Result res;
    const double t0 = cpu_now();
    const Status st = s->est.estimate(v, Budget{1}, seed, &res);
    *t = cpu_now() - t0;
    if (!ok(st)) return fail(s);
    *err = k::so3_geodesic_deg(res.map.R, Rt);
    if (pred) {
      *pred = view_angles_from_rotation(res.map.R);
      *has = true;
    }
  };
  point(slots_[kSRegPoint], &r->err_regression, &r->time_regression, &r->pred[kPredRegression],
        &r->has_pred[kPredRegression]);
  point(slots_[kSMdnPoint], &r->err_mdn_mean, &r->time_mdn_mean, nullptr, nullptr);
  point(slots_[kSMdnPointMirror], &r->err_mdn_mean_mirror, &r->time_mdn_mean_mirror, nullptr, nullptr);

  std::vector<int> post_mle_step(size_t(N), -1);
  // One anytime run: the best-so-far after every step is the N-sample answer.
  auto anytime = [&](Slot* s, int map_curve, int mle_curve, int oracle_curve, int pred,
                     bool figure) {
    const bool wants_known = s == slots_[kSKnown] || s == slots_[kSKnownFull];
    const k::VoxelGrid* known = wants_known ? known_ : nullptr;
    if (wants_known && known == nullptr) return;  // no voxels for this object
    if (s == slots_[kSPersp] && r->track != "sensor") return;  // same as the posterior there
    for (int c : {map_curve, mle_curve, oracle_curve})
      if (c >= 0) {
        r->curve[c].assign(size_t(N), -1.0f);
        r->time[c].assign(size_t(N), -1.0f);
      }
    const double t0 = cpu_now();
    Status st = s->est.begin(v, seed, N, known);
    double t = cpu_now() - t0;
    if (!ok(st)) return fail(s);
    float best_oracle = 1e9f, worst = -1.0f, worst_r[3] = {0, 0, 0};
    for (int i = 0; i < N; ++i) {
      Candidate drawn;
      const double a = cpu_now();
      st = s->est.step(&drawn);
      t += cpu_now() - a;
      if (!ok(st)) return fail(s);
      const Result& res = s->est.result();
      if (map_curve >= 0) {
        r->curve[map_curve][i] = k::so3_geodesic_deg(res.map.R, Rt);
        r->time[map_curve][i] = float(t);
      }
      if (mle_curve >= 0) {
        r->curve[mle_curve][i] = k::so3_geodesic_deg(res.mle.R, Rt);
        r->time[mle_curve][i] = float(t);
        if (s->opt.mode == Mode::kPosterior) post_mle_step[i] = res.mle_candidate.step;
        if (s->opt.mode == Mode::kLikelihood && post_mle_step[i] >= 0 &&
            post_mle_step[i] != res.mle_candidate.step)
          ++r->mle_mismatch;
      }
      if (oracle_curve >= 0 || figure) {
        float Rc[9];
        crop_pose(res.ray_R, drawn.r_crop, Rc);
        const float e = k::so3_geodesic_deg(Rc, Rt);
        best_oracle = std::min(best_oracle, e);
        if (e > worst) {
          worst = e;
          std::memcpy(worst_r, drawn.r_crop, sizeof worst_r);
        }
        if (oracle_curve >= 0) {
          r->curve[oracle_curve][i] = best_oracle;
          r->time[oracle_curve][i] = float(t);
        }
      }
    }
    const Result& res = s->est.result();
    if (pred >= 0) {
      r->pred[pred] = view_angles_from_rotation(mle_curve >= 0 && map_curve < 0 ? res.mle.R : res.map.R);
      r->has_pred[pred] = true;
    }
    // Figure 2 wants a clear contrast: the best MAP so far next to a sample
    // at least 45 degrees worse (any model, even an untrained one, gives one).
    const float good = figure ? r->curve[map_curve][N - 1] : 0.0f;
    if (figure && r->track == "ortho" && worst - good > 45.0f &&
        (!fig_.valid || good < fig_.good_err)) {
      const ModelDesc& m = *s->model;
      const int c = m.input, px = c * c;
      // Built aside and kept only when complete, so a failed build leaves
      // the previous example in place.
      FigureExample f;
      f.object = r->object;
      f.cls = r->cls;
      f.object_index = r->object_index;
      f.view = r->view;
      f.crop = c;
      f.good_err = good;
      f.poor_err = worst;
      for (int j = 0; j < 3; ++j) {
        f.depth[j].assign(size_t(px), 0.0f);
        f.sdf[j].assign(size_t(px), 0.0f);
        f.mask[j].assign(size_t(px), 0);
      }
      // The input crop and its SDF as the estimator saw them, the two
      // candidates through the estimator's own renderer (renderer.h).
      const FrameState& fr = s->est.frame();
      std::memcpy(f.depth[0].data(), fr.crop_depth, sizeof(float) * size_t(px));
      std::memcpy(f.mask[0].data(), fr.crop_mask, size_t(px));
      std::memcpy(f.sdf[0].data(), fr.crop_sdf, sizeof(float) * size_t(px));
      std::vector<uint8_t> scratch(render_scratch_bytes(c));
      const float* rc[2] = {res.top[0].r_crop, worst_r};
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
  };
  anytime(slots_[kSPost], kPosteriorMap, kPosteriorMle, kMdnOracle, kPredPosterior, true);
  anytime(slots_[kSLik], -1, kLikelihood, -1, kPredLikelihood, false);
  anytime(slots_[kSMeansFirst], kMeansFirstMap, -1, -1, kPredMeansFirst, false);
  anytime(slots_[kSDepth], kDepthResidualMap, -1, -1, kPredDepthResidual, false);
  anytime(slots_[kSUniform], kUniformSdf, -1, kUniformOracle, -1, false);
  anytime(slots_[kSKnown], kKnownShapeMap, -1, -1, kPredKnownShape, false);
  anytime(slots_[kSPersp], kPerspectiveMap, -1, -1, kPredPerspective, false);
  anytime(slots_[kSSdfWeight], kSdfWeightMap, -1, -1, -1, false);
  anytime(slots_[kSMirror], kMirrorTtaMap, -1, -1, kPredMirrorTta, false);
  anytime(slots_[kSMirrorDepth], kMirrorDepthMap, -1, -1, -1, false);
  anytime(slots_[kSKnownFull], kKnownFullMap, -1, -1, -1, false);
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
  auto base_record = [&](const char* track, int i) {
    ViewRecord r;
    r.object = obj.name;
    r.cls = obj.cls;
    r.track = track;
    r.object_index = oi;
    r.view = i;
    r.seed = mix(o_.seed, 0xE5A1ull + (track[0] == 's'), uint64_t(oi), uint64_t(i));
    return r;
  };
  auto done = [&]() {
    if (on_view) on_view(on_view_ctx);
  };
  // The object's own voxels in the model's grid (the data pipeline's
  // voxelizer, as for the training targets): the known-shape rows.
  auto known = std::make_unique<k::VoxelGrid>();
  known_ = nullptr;
  {
    std::vector<uint8_t> occ;
    data::VoxelStats vs;
    std::string verr;
    if (data::voxelize_solid(obj.mesh, m.grid, &occ, &vs, &verr) &&
        ok(k::voxel_grid_build_u8(occ.data(), m.grid, known.get())) && known->occupied > 0)
      known_ = known.get();
  }
  if (o_.ortho) {
    data::OrthoRenderer ren;
    if (!ren.set_mesh(obj.mesh, error)) return false;
    const int res = o_.render_res;
    std::vector<float> depth(size_t(res) * res);
    std::vector<uint8_t> mask(depth.size());
    const k::Camera cam{float(res / o_.window), float(res / o_.window), 0.0f, 0.0f, 1};
    for (int i = 0; i < o_.views_per_object; ++i) {
      ViewRecord r = base_record("ortho", i);
      data::SplitMix rng{mix(o_.seed, 0x0B7Aull, uint64_t(oi), uint64_t(i))};
      bool have = false;
      // As in the data pipeline: a degenerate silhouette is redrawn, a bounded number of times.
      for (int attempt = 0; attempt < 20 && !have; ++attempt) {
        const data::ViewAngles a = data::sample_view(&rng);
        const auto R = data::view_rotation(a);
        ren.render(R, res, o_.window, depth.data(), mask.data());
        k::DepthImage img;
        img.width = img.height = res;
        img.depth_m = depth.data();
        img.mask = mask.data();
        k::AdapterInfo info;
        if (!ok(k::adapt_view(img, cam, ap, crop.data(), cmask.data(), &info))) continue;
        for (int j = 0; j < 9; ++j) r.R_true[j] = float(R[j]);
        r.truth = view_angles_from_rotation(R.data());
        have = true;
        run_view(View{img, cam}, &r);
      }
      if (!have) r.error = "20 draws gave no usable silhouette";
      out->push_back(std::move(r));
      done();
    }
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
    for (int i = 0; i < o_.views_per_object; ++i) {
      ViewRecord r = base_record("sensor", i);
      data::SplitMix rng{mix(o_.seed, 0x5E25ull, uint64_t(oi), uint64_t(i))};
      bool have = false;
      for (int attempt = 0; attempt < 20 && !have; ++attempt) {
        const data::ViewAngles a = data::sample_view(&rng);
        const auto R = data::view_rotation(a);
        data::SensorView sv;
        k::AdapterInfo info;
        if (!data::sensor_view(sp, ren, metric, R.data(), 1.0, &rng, r.seed, &buf, ap, crop.data(),
                               cmask.data(), &info, &sv)) {
          r.error = sv.reject;
          continue;
        }
        k::DepthImage img;
        img.width = sp.width;
        img.height = sp.height;
        img.depth_mm = buf.depth_mm.data();
        img.mask = buf.noisy_mask.data();
        for (int j = 0; j < 9; ++j) r.R_true[j] = float(R[j]);
        r.truth = view_angles_from_rotation(R.data());
        r.distance_m = sv.placement.t[2];
        r.fill = sv.fill;
        r.off_centre = sv.placement.off_centre;
        r.error.clear();
        have = true;
        run_view(View{img, cam}, &r);
      }
      out->push_back(std::move(r));
      done();
    }
  }
  return true;
}

bool load_test_objects(const std::string& manifest, const std::string& cache, data::Split split,
                       const std::vector<std::string>& classes, std::vector<EvalObject>* out,
                       std::vector<std::string>* skipped, std::string* error) {
  std::vector<data::ManifestEntry> entries;
  if (!data::read_manifest(manifest, &entries, error)) return false;
  std::string base = manifest;
  const size_t slash = base.find_last_of('/');
  base = slash == std::string::npos ? "." : base.substr(0, slash);
  const std::set<std::string> want(classes.begin(), classes.end());
  for (const auto& e : entries) {
    if (e.split != split) continue;
    if (!want.empty() && !want.count(e.cls)) continue;
    EvalObject o;
    o.name = e.name;
    o.cls = e.cls;
    float metric[3];
    std::string err;
    double ext[3];
    if (!data::load_entry_mesh(e, cache, base, &o.mesh, metric, &err) ||
        !data::normalize_canonical(&o.mesh, ext, &err)) {
      skipped->push_back(e.name + ": " + err);
      continue;
    }
    o.metric_scale = std::max({double(metric[0]), double(metric[1]), double(metric[2])});
    out->push_back(std::move(o));
  }
  return true;
}

// ---- aggregation -----------------------------------------------------------

TrackAggregate aggregate(const std::vector<ViewRecord>& recs, const std::string& track, int steps,
                         const std::vector<std::string>& bin_classes) {
  TrackAggregate a;
  a.track = track;
  std::vector<const ViewRecord*> rs;
  for (const auto& r : recs) {
    if (r.track != track) continue;
    if (std::find(a.classes.begin(), a.classes.end(), r.cls) == a.classes.end())
      a.classes.push_back(r.cls);
    a.views[r.cls]++;
    a.views["all"]++;
    if (!r.ok) {
      a.failed[r.cls]++;
      a.failed["all"]++;
      continue;
    }
    rs.push_back(&r);
  }
  a.classes.push_back("all");
  auto in = [](const ViewRecord* r, const std::string& c) { return c == "all" || r->cls == c; };

  auto add_point = [&](const char* label, const char* key, double ViewRecord::*err,
                       double ViewRecord::*t) {
    Row row{label, key, 0, {}, -1};
    std::vector<double> times;
    for (const auto& c : a.classes) {
      std::vector<double> e;
      std::vector<int> obj;
      for (auto* r : rs)
        if (in(r, c) && r->*err >= 0) {
          e.push_back(r->*err);
          obj.push_back(r->object_index);
        }
      if (e.empty()) continue;
      Summary s = summarize(e);
      s.ci95_objects = ci95_clustered(e, obj);
      row.per_class[c] = s;
    }
    for (auto* r : rs)
      if (r->*t >= 0) times.push_back(r->*t);
    if (times.empty()) return;
    row.runtime_median_s = median(times);
    a.rows.push_back(row);
  };
  auto add_curve = [&](const char* label, int curve, int n) {
    if (n > steps) return;
    Row row{label, curve_name(curve), n, {}, -1};
    std::vector<double> times;
    for (const auto& c : a.classes) {
      std::vector<double> e;
      std::vector<int> obj;
      for (auto* r : rs)
        if (in(r, c) && int(r->curve[curve].size()) >= n) {
          e.push_back(r->curve[curve][size_t(n - 1)]);
          obj.push_back(r->object_index);
        }
      if (e.empty()) continue;
      Summary s = summarize(e);
      s.ci95_objects = ci95_clustered(e, obj);
      row.per_class[c] = s;
    }
    for (auto* r : rs)
      if (int(r->time[curve].size()) >= n) times.push_back(r->time[curve][size_t(n - 1)]);
    if (times.empty()) return;
    row.runtime_median_s = median(times);
    a.rows.push_back(row);
  };
  std::vector<int> ns;
  for (int n : {5, 25, 100})
    if (n <= steps) ns.push_back(n);
  if (ns.empty() || ns.back() != steps) ns.push_back(steps);
  for (int n : ns) add_curve("HBEO-MDN Likelihood", kLikelihood, n);
  for (int n : ns) add_curve("HBEO-MDN Posterior", kPosteriorMap, n);
  add_point("HBEO (regression)", "hbeo_regression", &ViewRecord::err_regression,
            &ViewRecord::time_regression);
  add_curve("Random Sample + Oracle", kUniformOracle, steps);
  add_curve("Random Sample + SDF Error", kUniformSdf, steps);
  add_point("HBEO-MDN top mean (beyond the paper)", "mdn_top_mean", &ViewRecord::err_mdn_mean,
            &ViewRecord::time_mdn_mean);
  add_point("HBEO-MDN point estimate + test-time mirror (beyond the paper)", "mdn_mirror_point",
            &ViewRecord::err_mdn_mean_mirror, &ViewRecord::time_mdn_mean_mirror);
  for (int n : ns) add_curve("Posterior + means first (beyond the paper)", kMeansFirstMap, n);
  for (int n : ns) add_curve("Posterior + depth residual (beyond the paper)", kDepthResidualMap, n);
  for (int n : ns) add_curve("Posterior + silhouette weight w (beyond the paper)", kSdfWeightMap, n);
  for (int n : ns) add_curve("Posterior + test-time mirror (beyond the paper)", kMirrorTtaMap, n);
  for (int n : ns)
    add_curve("Posterior + test-time mirror + depth residual (beyond the paper)", kMirrorDepthMap, n);
  for (int n : ns) add_curve("Posterior + known shape: the object's own voxels (beyond the paper)", kKnownShapeMap, n);
  for (int n : ns)
    add_curve("Posterior + known shape + test-time mirror + depth residual (beyond the paper)",
              kKnownFullMap, n);
  for (int n : ns) add_curve("Posterior + perspective verifier (beyond the paper)", kPerspectiveMap, n);
  add_curve("MDN samples + Oracle (beyond the paper)", kMdnOracle, steps);

  for (const auto& c : a.classes) {
    for (int cv = 0; cv < kNumCurves; ++cv) {
      CurveStats cs;
      for (int n = 1; n <= steps; ++n) {
        std::vector<double> e;
        for (auto* r : rs)
          if (in(r, c) && int(r->curve[cv].size()) >= n) e.push_back(r->curve[cv][size_t(n - 1)]);
        if (e.empty()) break;
        const Summary s = summarize(e);
        const double h = std::isnan(s.ci95) ? 0.0 : s.ci95;
        cs.mean.push_back(s.mean);
        cs.lo.push_back(s.mean - h);
        cs.hi.push_back(s.mean + h);
      }
      if (!cs.mean.empty()) a.curves[c][cv] = cs;
    }
  }

  const double deg = 180.0 / data::kPi;
  for (const auto& c : bin_classes) {
    if (std::find(a.classes.begin(), a.classes.end(), c) == a.classes.end()) continue;
    for (int p = 0; p < kNumPred; ++p) {
      std::vector<double> paz, taz, pel, tel;
      for (auto* r : rs)
        if (in(r, c) && r->has_pred[p]) {
          paz.push_back(r->pred[p].azimuth * deg);
          taz.push_back(r->truth.azimuth * deg);
          pel.push_back(r->pred[p].elevation * deg);
          tel.push_back(r->truth.elevation * deg);
        }
      if (paz.empty()) continue;
      ChairBins b;
      b.method = pred_name(p);
      b.n = int(paz.size());
      for (int j = 0; j < 4; ++j) b.az[j] = bin_accuracy(paz, taz, kBinsAz[j], true);
      for (int j = 0; j < 3; ++j) b.el[j] = bin_accuracy(pel, tel, kBinsEl[j], false);
      a.bins[c].push_back(b);
    }
  }
  {
    std::map<std::string, std::vector<const ViewRecord*>> by_object;
    for (auto* r : rs)
      if (int(r->curve[kPosteriorMap].size()) >= steps) by_object[r->object].push_back(r);
    // Errors of one curve at N = steps over the views that ran it.
    auto errors_at = [&](const std::vector<const ViewRecord*>& v, int curve) {
      std::vector<double> e;
      for (auto* r : v)
        if (int(r->curve[curve].size()) >= steps) e.push_back(r->curve[curve][size_t(steps - 1)]);
      return e;
    };
    auto mean_or_unset = [&](const std::vector<double>& e) { return e.empty() ? -1.0 : summarize(e).mean; };
    for (const auto& kv : by_object) {
      ObjectStats o;
      o.object = kv.first;
      o.cls = kv.second.front()->cls;
      o.views = int(kv.second.size());
      const std::vector<double> post = errors_at(kv.second, kPosteriorMap);
      const Summary s = summarize(post);
      o.posterior_mean = s.mean;
      o.posterior_gross = s.gross_rate;
      o.posterior_flip = summarize(post, 90.0).gross_rate;
      o.known_shape_mean = mean_or_unset(errors_at(kv.second, kKnownShapeMap));
      o.mdn_oracle_mean = mean_or_unset(errors_at(kv.second, kMdnOracle));
      a.objects.push_back(o);
    }
    auto rank = [&](const std::string& c) {
      return size_t(std::find(a.classes.begin(), a.classes.end(), c) - a.classes.begin());
    };
    std::sort(a.objects.begin(), a.objects.end(), [&](const ObjectStats& x, const ObjectStats& y) {
      if (x.cls != y.cls) return rank(x.cls) < rank(y.cls);
      if (x.posterior_mean != y.posterior_mean) return x.posterior_mean > y.posterior_mean;
      return x.object < y.object;
    });
  }
  long mism = 0, tot = 0;
  for (auto* r : rs) {
    mism += r->mle_mismatch;
    tot += steps;
  }
  a.mle_mismatch_rate = tot ? double(mism) / double(tot) : 0.0;
  return a;
}

}  // namespace hbeo::eval
