// results_markdown and merge_results (report.h): the section of
// docs/RESULTS.md between the eval markers, in its parts: the run, then per
// track the paper's tables 1-3, the hardest objects and the figure notes,
// then figure 2.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "report.h"

namespace hbeo::eval {

namespace {

std::string fmt(const char* f, double v) {
  char b[512];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// The paper's numbers (tables 1-3): class -> value; "runtime" in seconds.
struct PaperRow {
  const char* key;
  int n;
  double car, plane, couch, runtime;  // table 1 (mean deg)
  double gcar, gplane, gcouch;        // table 2 (gross %)
};
const PaperRow kPaper[] = {
    {"likelihood", 5, 6.92, 11.43, 10.84, 0.07, 3.73, 10.87, 9.57},
    {"likelihood", 25, 6.10, 10.81, 10.77, 0.13, 2.67, 9.78, 9.09},
    {"likelihood", 100, 6.26, 10.64, 10.80, 0.36, 2.80, 9.65, 8.95},
    {"posterior_map", 5, 4.83, 9.77, 9.59, 0.12, 1.80, 8.13, 8.09},
    {"posterior_map", 25, 3.70, 8.45, 8.12, 0.32, 1.20, 6.22, 6.38},
    {"posterior_map", 100, 3.23, 8.06, 7.50, 1.06, 0.93, 5.78, 5.95},
    {"hbeo_regression", 0, 9.45, 13.29, 18.84, 0.01, 6.87, 13.57, 31.27},
};
const PaperRow* paper_row(const std::string& key, int n) {
  for (const auto& p : kPaper)
    if (key == p.key && n == p.n) return &p;
  return nullptr;
}
double paper_value(const PaperRow* p, const std::string& cls, bool gross) {
  if (!p) return NAN;
  if (cls == "car") return gross ? p->gcar : p->car;
  if (cls == "airplane") return gross ? p->gplane : p->plane;
  if (cls == "sofa") return gross ? p->gcouch : p->couch;
  return NAN;
}
struct PaperBins {
  const char* label;
  const char* key;
  double v[7];
};
const PaperBins kPaperBins[] = {
    {"Render For CNN (paper, RGB)", "", {0.71, 0.63, 0.56, 0.40, 0.57, 0.56, 0.37}},
    {"Pix3D (paper, RGB)", "", {0.76, 0.73, 0.61, 0.49, 0.87, 0.70, 0.61}},
    {"HBEO (paper)", "hbeo_regression", {0.87, 0.76, 0.69, 0.53, 0.96, 0.91, 0.71}},
    {"HBEO-MDN Likelihood (paper)", "likelihood", {0.78, 0.73, 0.70, 0.59, 0.97, 0.93, 0.75}},
    {"HBEO-MDN Posterior (paper)", "posterior", {0.80, 0.76, 0.73, 0.62, 0.97, 0.93, 0.75}},
};

const char* bin_label(const std::string& key) {
  if (key == "hbeo_regression") return "HBEO (regression)";
  if (key == "likelihood") return "HBEO-MDN Likelihood, N = 100";
  if (key == "posterior") return "HBEO-MDN Posterior, N = 100";
  if (key == "means_first") return "Posterior + means first, N = 100";
  if (key == "depth_residual") return "Posterior + depth residual, N = 100";
  if (key == "known_shape") return "Posterior + known shape, N = 100";
  if (key == "perspective") return "Posterior + perspective verifier, N = 100";
  if (key == "mirror_tta") return "Posterior + test-time mirror, N = 100";
  return "?";
}

// "fx = fy = 525", or both when they differ.
std::string focal(const data::SensorParams& p) {
  if (p.fx == p.fy) return fmt("fx = fy = %g", p.fx);
  return fmt("fx = %g", p.fx) + fmt(", fy = %g", p.fy);
}

// A metric size in metres: two decimals below 10 m, one above.
std::string metres(double v) { return fmt(v < 10 ? "%.2f" : "%.1f", v); }
std::string size_range(double lo, double hi) {
  return lo == hi ? metres(lo) + " m" : metres(lo) + "–" + metres(hi) + " m";
}

// The track's objects per class at their metric size, and those none of
// whose views could be evaluated (out of range, or no usable silhouette):
// facts of this run's objects, not of any one manifest.
void metric_sizes_md(std::ostream& md, const TrackAggregate& a) {
  std::string sizes, lost;
  for (const auto& g : a.class_groups) {
    if (g.size_lo_m > 0 || g.unevaluated_size_lo_m > 0) {
      const double lo = g.size_lo_m > 0 && (g.unevaluated_size_lo_m < 0 || g.size_lo_m < g.unevaluated_size_lo_m)
                            ? g.size_lo_m : g.unevaluated_size_lo_m;
      const double hi = std::max(g.size_hi_m, g.unevaluated_size_hi_m);
      sizes += (sizes.empty() ? "" : ", ") + g.name + " " + size_range(lo, hi);
    }
    if (g.objects_unevaluated > 0)
      lost += (lost.empty() ? "" : ", ") + g.name + " " + std::to_string(g.objects_unevaluated) + " of " +
              std::to_string(g.objects) +
              (g.unevaluated_size_lo_m > 0 ? " (" + size_range(g.unevaluated_size_lo_m, g.unevaluated_size_hi_m) + ")"
                                           : std::string());
  }
  if (!sizes.empty()) md << " Metric sizes (longest extent) of this run's objects: " << sizes << ".";
  md << (lost.empty() ? std::string(" Every object had views evaluated.")
                      : " Objects with no view evaluated: " + lost + ".");
}

// The run: command, models, objects, views, budget, threads, conventions.
void intro_md(std::ostream& md, const RunInfo& info) {
  const EvalOptions& o = info.options;
  md << "## Evaluation (hbeo-eval)\n\n";
  if (!info.wrapper.empty())
    md << "Made by `" << info.wrapper << "`, which builds hbeo-eval and runs:\n\n    ";
  else
    md << "Made by:\n\n    ";
  md << info.command << "\n\n"
     << "MDN model `" << info.model << "` (CRC-32 ";
  {
    char b[32];
    std::snprintf(b, sizeof b, "%08x", info.model_crc);
    md << b << (info.model_note.empty() ? "" : "; " + info.model_note) << ")";
    if (!info.baseline.empty()) {
      std::snprintf(b, sizeof b, "%08x", info.baseline_crc);
      md << ", regression model `" << info.baseline << "` (CRC-32 " << b
         << (info.baseline_note.empty() ? "" : "; " + info.baseline_note) << ")";
    }
  }
  md << "; " << info.objects
     << (o.split == data::Split::kVal     ? " validation objects (the manifest's val split), "
         : o.split == data::Split::kTrain ? " objects of the manifest's train split (a manifest the model was not trained on), "
                                          : " held-out objects (the manifest's test split), ")
     << o.views_per_object << " views per object and track, seed " << o.seed
     << ", anytime budget " << o.steps << " steps; "
     << (info.threads == 1 ? std::string("one worker thread") : std::to_string(info.threads) + " worker threads")
     << ", " << fmt("%.0f", info.wall_s) << " s wall in all. Every estimate goes through `hbeo::Estimator` (reference backend). "
     << "Errors are geodesic angles in degrees: mean ± half-width of its 95 % confidence "
     << "interval (Student t over views; views of one object are not independent, so the "
     << "interval is optimistic; `eval.json` also holds `ci95_objects_deg`, the interval over "
     << "per-object means), gross = error > 15°. Runtime: median per estimate over all "
     << "views of the track, in thread CPU time (begin + N steps, one thread; CPU time because "
     << "the machine is shared, so wall time would count other processes). *(paper: …)* is the "
     << "paper's ShapeNet number for the same method and N (couch = sofa; the paper has no "
     << "chair column in tables 1–2). Ablation parameters: depth residual w = "
     << fmt("%g", o.depth_residual_weight) << ", clip " << fmt("%g", o.depth_residual_clip)
     << " crop widths; silhouette weight w = " << fmt("%g", o.sdf_weight)
     << (o.default_library != nullptr
             ? "; default row with shape retrieval from " + std::to_string(o.default_library->count) + " exemplars (" +
                   o.default_library_name + ", not Options()'s)"
             : std::string())
     << (o.default_retrieval_candidates != Options{}.retrieval_candidates
             ? "; default rows trying " + std::to_string(o.default_retrieval_candidates) +
                   " exemplars (not Options()'s)"
             : std::string())
     << (o.default_top_k_separation_deg != Options{}.top_k_separation_deg
             ? "; default rows with a top-k separation of " + fmt("%g", o.default_top_k_separation_deg) +
                   "° (not Options()'s)"
             : std::string())
     << (o.default_top_k != Options{}.top_k
             ? "; default rows with top k " + std::to_string(o.default_top_k) + " (not Options()'s)"
             : std::string())
     << (o.default_rectify != Options{}.rectify
             ? std::string("; default rows with rectify ") + (o.default_rectify ? "on" : "off") + " (not Options()'s)"
             : std::string())
     << (o.default_depth_residual_weight != Options{}.depth_residual_weight
             ? "; default rows with depth-residual weight " + fmt("%g", o.default_depth_residual_weight) +
                   " (not Options()'s)"
             : std::string())
     << (o.default_refine_steps != Options{}.refine_steps || o.default_refine_step_deg != Options{}.refine_step_deg
             ? "; default rows with " + std::to_string(o.default_refine_steps) + " refinement steps from " +
                   fmt("%g", o.default_refine_step_deg) + "° (not Options()'s)"
             : std::string())
     << (o.default_completion_weight != Options{}.completion_weight
             ? "; default rows with completion weight " + fmt("%g", o.default_completion_weight) +
                   " (not Options()'s)"
             : std::string())
     << (o.default_perspective != Options{}.perspective
             ? std::string("; default rows with perspective ") + (o.default_perspective ? "on" : "off") +
                   " (not Options()'s)"
             : std::string())
     << ".\n\n";
  if (!info.skipped.empty()) {
    md << "Objects that failed to load (left out):\n\n";
    for (const auto& s : info.skipped) md << "- " << s << "\n";
    md << "\n";
  }
}

// The track's heading and its views evaluated per class.
void track_heading_md(std::ostream& md, const TrackAggregate& a, const EvalOptions& o) {
  if (a.track == "ortho")
    md << "### Orthographic track (the training renderer and view distribution)\n\n";
  else
    md << "### Sensor track (metric size, " << o.sensor_params.width << "×" << o.sensor_params.height
       << " pinhole " << focal(o.sensor_params) << ", σ = "
       << o.sensor_params.noise_mm_per_m2 << " mm·z², mm quantisation, jittered mask)\n\n";
  md << "Views evaluated per class:";
  for (size_t ci = 0; ci < a.classes.size(); ++ci) {
    const std::string& c = a.classes[ci];
    const int nv = a.views.count(c) ? a.views.at(c) : 0;
    const int nf = a.failed.count(c) ? a.failed.at(c) : 0;
    md << (ci ? ", " : " ") << c << " " << nv - nf;
    if (nf) md << " (" << nf << " not evaluated)";
  }
  md << ".\n\n";
}

// One cell of table 1 (mean ± ci, table 0 here) or 2 (gross rate), with the paper's number.
void error_cell_md(std::ostream& md, const Summary& s, int table, double paper) {
  if (table == 0) {
    md << " " << fmt("%.2f", s.mean);
    if (!std::isnan(s.ci95)) md << " ± " << fmt("%.2f", s.ci95);
  } else {
    md << " " << fmt("%.1f %%", 100.0 * s.gross_rate);
  }
  if (!std::isnan(paper)) md << (table == 0 ? fmt(" *(paper: %.2f)*", paper) : fmt(" *(paper: %.2f %%)*", paper));
  md << " |";
}

// Table 1 (table 0: mean error and runtime) or table 2 (table 1: gross-error rate).
void error_table_md(std::ostream& md, const TrackAggregate& a, int table) {
  md << (table == 0 ? "**Mean angular error (deg), table 1**\n\n"
                    : "**Gross-error rate (> 15°), table 2**\n\n");
  md << "| Method | N |";
  for (const auto& c : a.classes) md << " " << c << " |";
  if (table == 0) md << " Runtime |";
  md << "\n|---|---|";
  for (size_t i = 0; i < a.classes.size(); ++i) md << "---|";
  if (table == 0) md << "---|";
  md << "\n";
  for (const auto& r : a.rows) {
    md << "| " << r.method << " | " << (r.n_steps ? std::to_string(r.n_steps) : "—") << " |";
    const PaperRow* pr = paper_row(r.key, r.n_steps);
    for (const auto& c : a.classes) {
      auto it = r.per_class.find(c);
      if (it == r.per_class.end())
        md << " — |";
      else
        error_cell_md(md, it->second, table, paper_value(pr, c, table == 1));
    }
    if (table == 0) {
      md << " " << fmt("%.4f s", r.runtime_median_s);
      if (pr) md << fmt(" *(paper: %.2f s, GPU)*", pr->runtime);
      md << " |";
    }
    md << "\n";
  }
  md << "\n";
}

// The main rows' symmetry-aware mean error (table 0) or gross rate (table 1):
// min over the object's symmetry group of the angle to R_true g, with the
// plain figure beside it where the two differ.
void sym_table_md(std::ostream& md, const TrackAggregate& a, int table) {
  static const char* kKeys[] = {"posterior_map", "default", "known_default", "hbeo_regression",
                                "uniform_oracle", "mdn_oracle"};
  std::vector<const Row*> rows;
  for (const auto& r : a.rows)
    for (const char* k : kKeys)
      if (r.key == k && !r.sym_per_class.empty()) rows.push_back(&r);
  if (rows.empty()) return;
  std::stable_sort(rows.begin(), rows.end(), [&](const Row* x, const Row* y) {
    auto rank = [&](const std::string& k) {
      for (size_t i = 0; i < sizeof kKeys / sizeof kKeys[0]; ++i)
        if (k == kKeys[i]) return i;
      return size_t(99);
    };
    return rank(x->key) < rank(y->key);
  });
  md << (table == 0 ? "**Symmetry-aware mean error (deg)**"
                    : "**Symmetry-aware gross-error rate (> 15°)**")
     << " (min over the object's rotation symmetry group G of the angle between the estimate and "
        "R_true·g; the group of each object is detected from its voxels, see the symmetry table "
        "below; *(plain …)*: the geodesic error of the tables above where it differs)\n\n";
  md << "| Method | N |";
  for (const auto& c : a.classes) md << " " << c << " |";
  md << "\n|---|---|";
  for (size_t i = 0; i < a.classes.size(); ++i) md << "---|";
  md << "\n";
  for (const Row* r : rows) {
    md << "| " << r->method << " | " << (r->n_steps ? std::to_string(r->n_steps) : "—") << " |";
    for (const auto& c : a.classes) {
      auto it = r->sym_per_class.find(c);
      auto pl = r->per_class.find(c);
      if (it == r->sym_per_class.end()) {
        md << " — |";
        continue;
      }
      const Summary& s = it->second;
      if (table == 0) {
        md << " " << fmt("%.2f", s.mean);
        if (!std::isnan(s.ci95)) md << " ± " << fmt("%.2f", s.ci95);
        if (pl != r->per_class.end() && std::fabs(pl->second.mean - s.mean) >= 0.005)
          md << fmt(" *(plain %.2f)*", pl->second.mean);
      } else {
        md << " " << fmt("%.1f %%", 100.0 * s.gross_rate);
        if (pl != r->per_class.end() && std::fabs(pl->second.gross_rate - s.gross_rate) >= 0.0005)
          md << fmt(" *(plain %.1f %%)*", 100.0 * pl->second.gross_rate);
      }
      md << " |";
    }
    md << "\n";
  }
  md << "\n";
}

// Each evaluated object's detected rotation symmetry (once for the run: it
// depends on the object only) with the IoU values that decided it.
void symmetry_md(std::ostream& md, const std::vector<TrackAggregate>& aggs) {
  std::vector<const ObjectStats*> objs;
  std::vector<std::string> classes;
  for (const auto& a : aggs)
    for (const auto& o : a.objects) {
      if (std::any_of(objs.begin(), objs.end(), [&](const ObjectStats* x) { return x->object == o.object; }))
        continue;
      objs.push_back(&o);
      if (std::find(classes.begin(), classes.end(), o.cls) == classes.end()) classes.push_back(o.cls);
    }
  if (objs.empty()) return;
  md << "### Rotation symmetry of the evaluated objects\n\n"
     << "Detected from each object's voxels (the known-shape rows' " << "grid, canonical frame: +Y up, "
        "+X front): IoU of the occupancy with its copy turned 180° and 90° about up, the least IoU "
        "over turns of " << kSymContinuousStepDeg << "°, " << 2 * kSymContinuousStepDeg << "°, …, 180° about up "
        "(nearest-voxel resampling), and turned 180° about the front (X) and side (Z) axes. A turn is a "
        "symmetry at IoU ≥ " << fmt("%.2f", kSymIouDiscrete) << " (quarter and half turns), continuous "
        "about up when every sampled turn reaches " << fmt("%.2f", kSymIouContinuous)
     << " (docs/eval.md, \"Symmetry-aware error\"). Groups per class:";
  for (size_t ci = 0; ci < classes.size(); ++ci) {
    std::map<std::string, int> n;
    std::vector<std::string> order;
    for (const auto* o : objs)
      if (o->cls == classes[ci]) {
        const std::string g = sym_group_name(o->sym.group);
        if (!n.count(g)) order.push_back(g);
        n[g]++;
      }
    md << (ci ? "; " : " ") << classes[ci] << ":";
    for (size_t k = 0; k < order.size(); ++k) md << (k ? ", " : " ") << order[k] << " " << n[order[k]];
  }
  md << ".\n\n";
  auto row = [&](const ObjectStats* o) {
    const Symmetry& s = o->sym;
    md << "| " << o->object << " | " << o->cls << " | " << sym_group_name(s.group) << " |";
    for (double v : {s.iou_up180, s.iou_up90, s.iou_up_min, s.iou_front180, s.iou_side180})
      md << " " << (s.detected ? fmt("%.2f", v) : std::string("—")) << " |";
    md << "\n";
  };
  const char* head =
      "| object | class | group | IoU 180° up | IoU 90° up | least IoU about up | IoU 180° front | IoU 180° side |\n"
      "|---|---|---|---|---|---|---|---|\n";
  int sym = 0;
  for (const auto* o : objs) sym += o->sym.group != SymGroup::kNone;
  if (sym > 0) {
    md << "Objects with a symmetry:\n\n" << head;
    for (const auto* o : objs)
      if (o->sym.group != SymGroup::kNone) row(o);
    md << "\n";
  }
  md << "<details><summary>Every object (" << objs.size() << ")</summary>\n\n" << head;
  for (const auto* o : objs) row(o);
  md << "\n</details>\n\n";
}

// Table 3 per bin set: discretised azimuth and elevation accuracy, ours and the paper's.
void bins_tables_md(std::ostream& md, const TrackAggregate& a) {
  for (const auto& kv : a.bins) {
    md << "**" << kv.first << ": discretised azimuth and elevation accuracy, table 3**\n\n"
       << "| Method | az 4 | az 8 | az 12 | az 24 | el 4 | el 6 | el 12 |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (const auto& b : kv.second) {
      md << "| " << bin_label(b.method) << " |";
      for (double v : b.az) md << " " << fmt("%.2f", v) << " |";
      for (double v : b.el) md << " " << fmt("%.2f", v) << " |";
      md << "\n";
    }
    for (const auto& p : kPaperBins) {
      md << "| *" << p.label << "* |";
      for (double v : p.v) md << " *" << fmt("%.2f", v) << "* |";
      md << "\n";
    }
    md << "\nAzimuth and elevation come from R (object → camera) by inverting the data "
          "pipeline's view construction R = Rz(roll)·Rx(el)·B·Ry(az) (training/data/render.h): "
          "the camera's direction in object coordinates is c = −Rᵀe_z = (cos az cos el, sin el, "
          "sin az cos el), so az = atan2(c_z, c_x), el = asin(c_y); +X (the front) faces the "
          "camera at az = el = 0. Azimuth bins are 360°/n wide and centred on 0° (a wrapped "
          "comparison: 355° and 3° share the front bin); elevation bins split [−90°, 90°] into n. "
          "The paper's rows are Pix3D chairs (real photographs; HBEO rows from rendered depth of the "
          "same views), ours are rendered views of this run's objects of class " << kv.first << ".\n\n";
  }
}

// Per class the objects with the highest posterior mean error.
void hardest_objects_md(std::ostream& md, const TrackAggregate& a, int steps) {
  if (a.objects.empty()) return;
  constexpr int kShow = 3;
  md << "**Hardest objects** (HBEO-MDN Posterior, N = " << steps << "; per class the " << kShow
     << " objects with the highest mean error; every object is in `eval.json`, `objects`)\n\n"
     << "| class | object | views | mean | > 15° | > 90° | known shape | MDN samples + Oracle |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, int> shown;
  for (const auto& s : a.objects) {
    if (shown[s.cls]++ >= kShow) continue;
    md << "| " << s.cls << " | " << s.object << " | " << s.views << " | " << fmt("%.1f", s.posterior_mean)
       << " | " << fmt("%.0f %%", 100.0 * s.posterior_gross) << " | " << fmt("%.0f %%", 100.0 * s.posterior_flip)
       << " | " << (s.known_shape_mean < 0 ? std::string("—") : fmt("%.1f", s.known_shape_mean)) << " | "
       << (s.mdn_oracle_mean < 0 ? std::string("—") : fmt("%.1f", s.mdn_oracle_mean)) << " |\n";
  }
  md << "\nMean and the known-shape and oracle columns in degrees; > 90°: the share of views "
        "more than 90° off (docs/eval.md on what such errors are); a low oracle with a high mean "
        "is a verifier failure, a high oracle a mixture that missed the pose.\n\n";
}

// The default run's classes: per true class, the share classified as its
// own class and the share a user's Options() answers with kPoseUnsupported
// (the predicted class is one the model gives no pose for), with the
// default row's error over the answered views beside the default's own.
void answers_md(std::ostream& md, const TrackAggregate& a, int steps) {
  if (a.answers.empty()) return;
  const Row *def = nullptr, *answered = nullptr;
  for (const auto& r : a.rows) {
    if (r.key == curve_name(kDefaultMap) && r.n_steps == steps) def = &r;
    if (r.key == "default_answered") answered = &r;
  }
  md << "**Classes and the poses a user gets** (default options; *no pose*: the predicted class is one "
        "the model gives no pose for, so `Options()` answers `kPoseUnsupported` with the class; "
        "the error columns are the default row over every view and over the answered views only, "
        "in degrees, > 15° in brackets)\n\n"
     << "| class | views | classified as itself | no pose | default, every view | default, answered views |\n"
     << "|---|---|---|---|---|---|\n";
  auto cell = [&](const Row* r, const std::string& c) {
    if (r == nullptr) return std::string("—");
    auto it = r->per_class.find(c);
    if (it == r->per_class.end()) return std::string("—");
    return fmt("%.1f", it->second.mean) + " (" + fmt("%.1f %%", 100.0 * it->second.gross_rate) + ")";
  };
  for (const auto& c : a.classes) {
    auto it = a.answers.find(c);
    if (it == a.answers.end()) continue;
    const ClassAnswers& x = it->second;
    const double n = x.views > 0 ? x.views : 1;
    md << "| " << c << " | " << x.views << " | "
       << fmt("%.1f %%", 100.0 * x.correct / n) << " | " << fmt("%.1f %%", 100.0 * x.no_pose / n) << " | " << cell(def, c) << " | "
       << (answered ? cell(answered, c) : cell(def, c)) << " |\n";
  }
  md << "\n";
}

// One table of groups (sources or families): objects, views evaluated, and
// the posterior's mean, interval, median and gross rate at N = steps.
void group_table_md(std::ostream& md, const std::vector<GroupStats>& gs, const Row* post,
                    const std::map<std::string, Summary> Row::*per, const char* what) {
  md << "| " << what << " | class | objects | views | mean | median | > 15° |\n|---|---|---|---|---|---|---|\n";
  for (const auto& g : gs) {
    md << "| " << g.name << " | " << (g.cls.empty() ? "—" : g.cls) << " | " << g.objects << " | "
       << g.views - g.failed << " |";
    auto it = (post->*per).find(g.name);
    if (it == (post->*per).end()) {
      md << " — | — | — |\n";
      continue;
    }
    const Summary& s = it->second;
    md << " " << fmt("%.2f", s.mean);
    if (!std::isnan(s.ci95)) md << " ± " << fmt("%.2f", s.ci95);
    md << " | " << fmt("%.2f", s.median) << " | " << fmt("%.1f %%", 100.0 * s.gross_rate) << " |\n";
  }
}

// The per-source and per-family breakdown beside the per-class tables
// (only when the records name sources or families).
void groups_md(std::ostream& md, const TrackAggregate& a, int steps) {
  const Row* post = nullptr;
  for (const auto& r : a.rows)
    if (r.key == curve_name(kPosteriorMap) && r.n_steps == steps) post = &r;
  if (!post || (a.sources.empty() && a.families.empty())) return;
  md << "**By source and family** (HBEO-MDN Posterior, N = " << steps
     << "; mean ± 95 % interval in degrees; every row of the tables above is in `eval.json`, "
        "`rows[].sources` and `rows[].families`)\n\n";
  if (!a.sources.empty()) {
    group_table_md(md, a.sources, post, &Row::per_source, "source");
    md << "\n";
  }
  if (!a.families.empty()) {
    md << "<details><summary>Per family (" << a.families.size() << " families)</summary>\n\n";
    group_table_md(md, a.families, post, &Row::per_family, "family");
    md << "\n</details>\n\n";
  }
}

// The track's figure 3 (when made), the sensor track's frame and range notes,
// the likelihood-mode check.
void track_notes_md(std::ostream& md, const TrackAggregate& a, const EvalOptions& o, const std::string& fig) {
  if (!fig.empty())
    md << "![mean error against N, " << a.track << "](" << fig << ")\n\n"
       << "Mean error against the number of samples N (like the paper's figure 3), shaded: 95 % "
          "confidence band of the mean; one posterior run of " << o.steps
       << " steps gives the whole curve (best-so-far after each step).\n\n";
  if (a.track == "sensor") {
    const data::SensorParams& p = o.sensor_params;
    const double off = p.off_centre_fraction;
    md << "Pose compared in the camera frame; the runtime maps the crop's pose back through "
          "the ray rotation of the crop centre. Distances put the object's height at "
       << fmt("%g", 100.0 * p.fill_lo) << "–" << fmt("%g", 100.0 * p.fill_hi)
       << " % of the image (pushed back where its width would not fit), "
       << (off == 0.5 ? std::string("half the views") : fmt("%g %% of the views", 100.0 * off))
       << " off-centre; objects that cannot be seen within " << fmt("%g", p.max_range_m)
       << " m are not evaluated.";
    metric_sizes_md(md, a);
    md << "\n\n";
  }
  md << fmt("Likelihood-mode run against the MLE of the posterior run: %.4f of the steps "
            "picked a different sample (0 expected: both take the highest density over the "
            "same draws).\n\n", a.mle_mismatch_rate);
}

// Figure 2: the input and two candidates, depth over SDF.
void sdf_figure_md(std::ostream& md, const FigureExample& fig, const std::string& fig2) {
  if (!fig.valid || fig2.empty()) return;
  md << "![input and candidates: depth and SDF](" << fig2 << ")\n\n"
     << "Like the paper's figure 2: a " << fig.cls << " (" << fig.object << ", view " << fig.view
     << "). Columns: the input crop, the MAP candidate (" << fmt("%.1f", fig.good_err)
     << "° off), the worst of the drawn samples (" << fmt("%.1f", fig.poor_err)
     << "° off), each raycast from the predicted shape. Top: depth (near = bright); bottom: "
        "SDF of the silhouette (blue inside, red outside, one colour scale). The good "
        "candidate's SDF matches the input's; the poor one's does not (paper eq. 7).\n\n";
}

}  // namespace

std::string results_markdown(const RunInfo& info, const std::vector<TrackAggregate>& aggs,
                             const std::vector<std::string>& figs, const FigureExample& fig,
                             const std::string& fig2) {
  std::ostringstream md;
  intro_md(md, info);
  for (size_t ti = 0; ti < aggs.size(); ++ti) {
    const TrackAggregate& a = aggs[ti];
    track_heading_md(md, a, info.options);
    error_table_md(md, a, 0);
    error_table_md(md, a, 1);
    sym_table_md(md, a, 0);
    sym_table_md(md, a, 1);
    answers_md(md, a, info.options.steps);
    bins_tables_md(md, a);
    hardest_objects_md(md, a, info.options.steps);
    groups_md(md, a, info.options.steps);
    track_notes_md(md, a, info.options, ti < figs.size() ? figs[ti] : std::string());
  }
  symmetry_md(md, aggs);
  sdf_figure_md(md, fig, fig2);
  return md.str();
}

bool merge_results(const std::string& path, const std::string& section, std::string* error) {
  const std::string b = "<!-- eval:begin -->", e = "<!-- eval:end -->";
  std::string text;
  {
    std::ifstream f(path);
    if (f) {
      std::stringstream ss;
      ss << f.rdbuf();
      text = ss.str();
    }
  }
  const std::string block = b + "\n" + section + e;
  const size_t i = text.find(b), j = text.find(e);
  if (i != std::string::npos && j != std::string::npos && j > i) {
    text = text.substr(0, i) + block + text.substr(j + e.size());
  } else {
    if (text.empty()) text = "# hbeo results\n\n";
    if (text.back() != '\n') text += "\n";
    text += "\n" + block + "\n";
  }
  std::ofstream f(path);
  f << text;
  if (!f) {
    *error = "cannot write " + path;
    return false;
  }
  return true;
}

}  // namespace hbeo::eval
