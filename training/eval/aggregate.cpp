// aggregate(): one track's records into the paper's tables (1-3), the
// error-against-N curves (figure 3) and the per-object figures.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "evaluate.h"
#include "render.h"

namespace hbeo::eval {

bool is_paper_class(const std::string& cls) {
  return cls == "car" || cls == "airplane" || cls == "sofa" || cls == "chair";
}

namespace {

using Views = std::vector<const ViewRecord*>;

bool in_class(const ViewRecord* r, const std::string& c) {
  return c == "all" || r->cls == c || (c == kPaperClasses && is_paper_class(r->cls));
}

// The group keys of a record beside its class: its source, its family
// ("class/family"); empty when the record names none.
std::string source_key(const ViewRecord& r) { return r.source; }
std::string family_key(const ViewRecord& r) { return r.family.empty() ? std::string() : r.cls + "/" + r.family; }

// The track's groups by key (first-seen order): objects, views, failures and
// the metric-size ranges of the objects with and without an evaluated view.
template <class Key>
std::vector<GroupStats> group_stats(const std::vector<ViewRecord>& recs, const std::string& track, Key key) {
  std::vector<GroupStats> out;
  std::map<std::string, size_t> at;
  // group -> object -> (views that ran, metric size), objects in first-seen order
  std::map<std::string, std::vector<std::string>> objs;
  std::map<std::string, std::map<std::string, std::pair<int, double>>> per;
  for (const auto& r : recs) {
    if (r.track != track) continue;
    const std::string k = key(r);
    if (k.empty()) continue;
    if (!at.count(k)) {
      at[k] = out.size();
      GroupStats g;
      g.name = k;
      g.cls = r.cls;
      out.push_back(g);
    }
    GroupStats& g = out[at[k]];
    if (("," + g.cls + ",").find("," + r.cls + ",") == std::string::npos) g.cls += "," + r.cls;
    g.views++;
    if (!r.ok) g.failed++;
    auto& o = per[k];
    if (!o.count(r.object)) {
      objs[k].push_back(r.object);
      o[r.object] = {0, r.metric_size_m};
    }
    if (r.ok) o[r.object].first++;
  }
  auto widen = [](double v, double* lo, double* hi) {
    if (!(v > 0)) return;
    if (*lo < 0 || v < *lo) *lo = v;
    if (*hi < 0 || v > *hi) *hi = v;
  };
  for (auto& g : out)
    for (const auto& name : objs[g.name]) {
      const auto& o = per[g.name][name];
      g.objects++;
      if (o.first > 0) {
        widen(o.second, &g.size_lo_m, &g.size_hi_m);
      } else {
        g.objects_unevaluated++;
        widen(o.second, &g.unevaluated_size_lo_m, &g.unevaluated_size_hi_m);
      }
    }
  return out;
}

// Summaries of the errors e (object ids obj) grouped by key.
template <class Key>
std::map<std::string, Summary> grouped(const std::vector<double>& e, const std::vector<int>& obj,
                                       const std::vector<const ViewRecord*>& who, Key key) {
  std::map<std::string, std::pair<std::vector<double>, std::vector<int>>> by;
  for (size_t i = 0; i < e.size(); ++i) {
    const std::string k = key(*who[i]);
    if (k.empty()) continue;
    by[k].first.push_back(e[i]);
    by[k].second.push_back(obj[i]);
  }
  std::map<std::string, Summary> out;
  for (const auto& kv : by) {
    Summary s = summarize(kv.second.first);
    s.ci95_objects = ci95_clustered(kv.second.first, kv.second.second);
    out[kv.first] = s;
  }
  return out;
}

// The track's classes in first-seen order, then "all"; view and failure
// counts; the views that ran.
Views collect_views(const std::vector<ViewRecord>& recs, TrackAggregate* a) {
  Views rs;
  for (const auto& r : recs) {
    if (r.track != a->track) continue;
    if (std::find(a->classes.begin(), a->classes.end(), r.cls) == a->classes.end())
      a->classes.push_back(r.cls);
    a->views[r.cls]++;
    a->views["all"]++;
    if (!r.ok) {
      a->failed[r.cls]++;
      a->failed["all"]++;
      continue;
    }
    rs.push_back(&r);
  }
  const bool paper = std::any_of(a->classes.begin(), a->classes.end(), is_paper_class);
  const bool other = !std::all_of(a->classes.begin(), a->classes.end(), is_paper_class);
  if (paper && other) {
    for (const auto& r : recs)
      if (r.track == a->track && is_paper_class(r.cls)) {
        a->views[kPaperClasses]++;
        if (!r.ok) a->failed[kPaperClasses]++;
      }
    a->classes.push_back(kPaperClasses);
  }
  a->classes.push_back("all");
  return rs;
}

// One table row: err(r) for every view where it is set (>= 0), per class
// (and sym(r), the symmetry-aware error, over the same views), and the
// median of time(r) over the views where that is set.
template <class Err, class Sym, class Time>
void add_row(TrackAggregate* a, const Views& rs, Row row, Err err, Sym sym, Time time) {
  for (const auto& c : a->classes) {
    std::vector<double> e, es;
    std::vector<int> obj, objs;
    for (auto* r : rs) {
      const double v = err(r);
      if (in_class(r, c) && v >= 0) {
        e.push_back(v);
        obj.push_back(r->object_index);
        const double w = sym(r);
        if (w >= 0) {
          es.push_back(w);
          objs.push_back(r->object_index);
        }
      }
    }
    if (e.empty()) continue;
    Summary s = summarize(e);
    s.ci95_objects = ci95_clustered(e, obj);
    row.per_class[c] = s;
    if (es.empty()) continue;
    Summary ss = summarize(es);
    ss.ci95_objects = ci95_clustered(es, objs);
    row.sym_per_class[c] = ss;
  }
  {  // the same errors by source and by family
    std::vector<double> e;
    std::vector<int> obj;
    std::vector<const ViewRecord*> who;
    for (auto* r : rs) {
      const double v = err(r);
      if (v >= 0) {
        e.push_back(v);
        obj.push_back(r->object_index);
        who.push_back(r);
      }
    }
    row.per_source = grouped(e, obj, who, source_key);
    row.per_family = grouped(e, obj, who, family_key);
  }
  std::vector<double> times;
  for (auto* r : rs) {
    const double t = time(r);
    if (t >= 0) times.push_back(t);
  }
  if (times.empty()) return;
  row.runtime_median_s = median(times);
  a->rows.push_back(row);
}

void add_point(TrackAggregate* a, const Views& rs, const char* label, const char* key,
               double ViewRecord::*err, double ViewRecord::*sym, double ViewRecord::*t) {
  add_row(a, rs, Row{label, key, 0, {}, -1, {}, {}, {}}, [&](const ViewRecord* r) { return r->*err; },
          [&](const ViewRecord* r) { return r->*sym; }, [&](const ViewRecord* r) { return r->*t; });
}

// A curve's answer after n steps (views that ran fewer steps are left out).
void add_curve(TrackAggregate* a, const Views& rs, int steps, const char* label, int curve, int n) {
  if (n > steps) return;
  auto at = [&](const std::vector<float>& v) {
    return int(v.size()) >= n ? double(v[size_t(n - 1)]) : -1.0;
  };
  add_row(a, rs, Row{label, curve_name(curve), n, {}, -1, {}, {}, {}},
          [&](const ViewRecord* r) { return at(r->curve[curve]); },
          [&](const ViewRecord* r) { return at(r->sym_curve[curve]); },
          [&](const ViewRecord* r) { return at(r->time[curve]); });
}

// The paper's rows (tables 1 and 2) and ours beside them, at N = 5, 25, 100
// and steps.
void add_table_rows(TrackAggregate* a, const Views& rs, int steps) {
  std::vector<int> ns;
  for (int n : {5, 25, 100})
    if (n <= steps) ns.push_back(n);
  if (ns.empty() || ns.back() != steps) ns.push_back(steps);
  auto curve_rows = [&](const char* label, int curve) {
    for (int n : ns) add_curve(a, rs, steps, label, curve, n);
  };
  // Rows with the completion phase: it re-ranks after the budget's last
  // step, so only N = steps is their method (a run with a smaller budget
  // would complete earlier).
  auto final_row = [&](const char* label, int curve) { add_curve(a, rs, steps, label, curve, steps); };
  curve_rows("HBEO-MDN Likelihood", kLikelihood);
  curve_rows("HBEO-MDN Posterior", kPosteriorMap);
  {  // Options()'s own counts (a run with other --default-* values says so in its report).
    const Options d;
    const std::string label = "Default options: Posterior + test-time mirror + depth residual + rectified pinhole "
                              "crop + shape retrieval from the model's library (" +
                              std::to_string(d.retrieval_candidates) + " exemplars tried at the top " +
                              std::to_string(d.top_k) + ") + " + std::to_string(d.refine_steps) +
                              " refinement moves against the exemplar (beyond the paper)";
    final_row(label.c_str(), kDefaultMap);
  }
  {  // What Options() gives a user: a pose only where the predicted class has one.
    const bool declines = std::any_of(rs.begin(), rs.end(), [](const ViewRecord* r) { return r->pred_no_pose; });
    auto answered = [&](const std::vector<float>& v, const ViewRecord* r) {
      return !r->pred_no_pose && int(v.size()) >= steps ? double(v[size_t(steps - 1)]) : -1.0;
    };
    if (declines)
      add_row(a, rs,
              Row{"Default options, only the views whose predicted class has a pose (the others get "
                  "kPoseUnsupported)",
                  "default_answered", steps, {}, -1, {}, {}, {}},
              [&](const ViewRecord* r) { return answered(r->curve[kDefaultMap], r); },
              [&](const ViewRecord* r) { return answered(r->sym_curve[kDefaultMap], r); },
              [&](const ViewRecord* r) { return answered(r->time[kDefaultMap], r); });
  }
  add_point(a, rs, "HBEO (regression)", "hbeo_regression", &ViewRecord::err_regression,
            &ViewRecord::sym_err_regression, &ViewRecord::time_regression);
  add_curve(a, rs, steps, "Random Sample + Oracle", kUniformOracle, steps);
  add_curve(a, rs, steps, "Random Sample + SDF Error", kUniformSdf, steps);
  add_point(a, rs, "HBEO-MDN top mean (beyond the paper)", "mdn_top_mean",
            &ViewRecord::err_mdn_mean, &ViewRecord::sym_err_mdn_mean, &ViewRecord::time_mdn_mean);
  add_point(a, rs, "HBEO-MDN point estimate + test-time mirror (beyond the paper)",
            "mdn_mirror_point", &ViewRecord::err_mdn_mean_mirror, &ViewRecord::sym_err_mdn_mean_mirror,
            &ViewRecord::time_mdn_mean_mirror);
  curve_rows("Posterior + means first (beyond the paper)", kMeansFirstMap);
  curve_rows("Posterior + depth residual (beyond the paper)", kDepthResidualMap);
  curve_rows("Posterior + silhouette weight w (beyond the paper)", kSdfWeightMap);
  curve_rows("Posterior + test-time mirror (beyond the paper)", kMirrorTtaMap);
  curve_rows("Posterior + test-time mirror + depth residual (beyond the paper)", kMirrorDepthMap);
  curve_rows("Posterior + known shape: the object's own voxels (beyond the paper)", kKnownShapeMap);
  curve_rows("Posterior + known shape + test-time mirror + depth residual (beyond the paper)",
             kKnownFullMap);
  curve_rows("Posterior + perspective verifier (beyond the paper)", kPerspectiveMap);
  curve_rows("Posterior + known shape + perspective verifier (beyond the paper)", kKnownPerspMap);
  curve_rows("Posterior + test-time mirror + depth residual + perspective verifier (beyond the paper)",
             kMirrorDepthPerspMap);
  curve_rows("Posterior + rectified pinhole crop (beyond the paper)", kRectifyMap);
  final_row("Posterior + shape-completion re-ranking of the top 16 (beyond the paper)",
             kCompletionMap);
  final_row("Posterior + test-time mirror + depth residual + shape-completion re-ranking (beyond the paper)",
             kMirrorDepthCompletionMap);
  final_row("Default options + known shape: the object's own voxels (beyond the paper)",
             kKnownDefaultMap);
  add_curve(a, rs, steps, "MDN samples + Oracle (beyond the paper)", kMdnOracle, steps);
  add_curve(a, rs, steps, "MDN samples on the rectified pinhole crop + Oracle (beyond the paper)",
            kRectifyOracle, steps);
}

// Figure 3: mean error and its 95 % interval after every N, per class and curve.
void add_curves(TrackAggregate* a, const Views& rs, int steps) {
  for (const auto& c : a->classes) {
    for (int cv = 0; cv < kNumCurves; ++cv) {
      CurveStats cs;
      for (int n = 1; n <= steps; ++n) {
        std::vector<double> e;
        for (auto* r : rs)
          if (in_class(r, c) && int(r->curve[cv].size()) >= n) e.push_back(r->curve[cv][size_t(n - 1)]);
        if (e.empty()) break;
        const Summary s = summarize(e);
        const double h = std::isnan(s.ci95) ? 0.0 : s.ci95;
        cs.mean.push_back(s.mean);
        cs.lo.push_back(s.mean - h);
        cs.hi.push_back(s.mean + h);
      }
      if (!cs.mean.empty()) a->curves[c][cv] = cs;
    }
  }
}

// Table 3: discretised azimuth / elevation accuracy of each prediction.
void add_bins(TrackAggregate* a, const Views& rs, const std::vector<std::string>& bin_classes) {
  const double deg = 180.0 / data::kPi;
  for (const auto& c : bin_classes) {
    if (std::find(a->classes.begin(), a->classes.end(), c) == a->classes.end()) continue;
    for (int p = 0; p < kNumPred; ++p) {
      std::vector<double> paz, taz, pel, tel;
      for (auto* r : rs)
        if (in_class(r, c) && r->has_pred[p]) {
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
      a->bins[c].push_back(b);
    }
  }
}

// Per object at N = steps: grouped by class in `classes` order, highest
// posterior mean first (ties: object name).
void add_objects(TrackAggregate* a, const Views& rs, int steps) {
  std::map<std::string, Views> by_object;
  for (auto* r : rs)
    if (int(r->curve[kPosteriorMap].size()) >= steps) by_object[r->object].push_back(r);
  // Errors of one curve at N = steps over the views that ran it.
  auto errors_at = [&](const Views& v, int curve, bool sym = false) {
    std::vector<double> e;
    for (auto* r : v) {
      const std::vector<float>& c = sym ? r->sym_curve[curve] : r->curve[curve];
      if (int(c.size()) >= steps) e.push_back(c[size_t(steps - 1)]);
    }
    return e;
  };
  auto mean_or_unset = [&](const std::vector<double>& e) { return e.empty() ? -1.0 : summarize(e).mean; };
  for (const auto& kv : by_object) {
    ObjectStats o;
    o.object = kv.first;
    o.cls = kv.second.front()->cls;
    o.source = kv.second.front()->source;
    o.family = kv.second.front()->family;
    o.metric_size_m = kv.second.front()->metric_size_m;
    o.views = int(kv.second.size());
    const std::vector<double> post = errors_at(kv.second, kPosteriorMap);
    const Summary s = summarize(post);
    o.posterior_mean = s.mean;
    o.posterior_gross = s.gross_rate;
    o.posterior_flip = summarize(post, 90.0).gross_rate;
    o.known_shape_mean = mean_or_unset(errors_at(kv.second, kKnownShapeMap));
    o.mdn_oracle_mean = mean_or_unset(errors_at(kv.second, kMdnOracle));
    o.sym = kv.second.front()->sym;
    const std::vector<double> post_sym = errors_at(kv.second, kPosteriorMap, true);
    if (!post_sym.empty()) {
      const Summary ss = summarize(post_sym);
      o.posterior_sym_mean = ss.mean;
      o.posterior_sym_gross = ss.gross_rate;
    }
    a->objects.push_back(o);
  }
  auto rank = [&](const std::string& c) {
    return size_t(std::find(a->classes.begin(), a->classes.end(), c) - a->classes.begin());
  };
  std::sort(a->objects.begin(), a->objects.end(), [&](const ObjectStats& x, const ObjectStats& y) {
    if (x.cls != y.cls) return rank(x.cls) < rank(y.cls);
    if (x.posterior_mean != y.posterior_mean) return x.posterior_mean > y.posterior_mean;
    return x.object < y.object;
  });
}

// The default run's classes per true class (views where it ran).
void add_answers(TrackAggregate* a, const Views& rs) {
  for (const auto& c : a->classes)
    for (auto* r : rs) {
      if (r->pred_cls.empty() || !in_class(r, c)) continue;
      ClassAnswers& x = a->answers[c];
      x.views++;
      x.correct += r->pred_cls == r->cls;
      x.no_pose += r->pred_no_pose;
    }
}

double mle_mismatch_rate(const Views& rs, int steps) {
  long mism = 0, tot = 0;
  for (auto* r : rs) {
    mism += r->mle_mismatch;
    tot += steps;
  }
  return tot ? double(mism) / double(tot) : 0.0;
}

}  // namespace

TrackAggregate aggregate(const std::vector<ViewRecord>& recs, const std::string& track, int steps,
                         const std::vector<std::string>& bin_classes) {
  TrackAggregate a;
  a.track = track;
  const Views rs = collect_views(recs, &a);
  add_table_rows(&a, rs, steps);
  add_curves(&a, rs, steps);
  add_bins(&a, rs, bin_classes);
  add_objects(&a, rs, steps);
  add_answers(&a, rs);
  a.mle_mismatch_rate = mle_mismatch_rate(rs, steps);
  a.class_groups = group_stats(recs, track, [](const ViewRecord& r) { return r.cls; });
  a.sources = group_stats(recs, track, source_key);
  a.families = group_stats(recs, track, family_key);
  return a;
}

}  // namespace hbeo::eval
