#include "report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

#include "render.h"

namespace hbeo::eval {

using json = nlohmann::ordered_json;

namespace {

constexpr int kRecordNs[] = {1, 5, 10, 25, 50, 100};
// The symmetry-aware errors in a record: at the N of the tables (5, 25, 100
// and the run's steps), only for objects with a group other than none (for
// those they equal the plain errors); keeps eval.json about as large.
bool sym_record_n(int n, int steps) { return n == 5 || n == 25 || n == 100 || n == steps; }

json symmetry_json(const Symmetry& s) {
  json x{{"group", sym_group_name(s.group)}, {"detected", s.detected}};
  if (s.detected)
    x["iou"] = {{"up_180", s.iou_up180}, {"up_90", s.iou_up90}, {"up_min", s.iou_up_min},
                {"front_180", s.iou_front180}, {"side_180", s.iou_side180}};
  return x;
}
const double kDeg = 180.0 / data::kPi;

json angles_json(const Angles& a) {
  return json{{"azimuth_deg", a.azimuth * kDeg}, {"elevation_deg", a.elevation * kDeg},
              {"roll_deg", a.roll * kDeg}};
}

json summary_json(const Summary& s) {
  return json{{"n", s.n},
              {"mean_deg", s.mean},
              {"ci95_deg", std::isnan(s.ci95) ? json(nullptr) : json(s.ci95)},
              {"ci95_objects_deg", std::isnan(s.ci95_objects) ? json(nullptr) : json(s.ci95_objects)},
              {"median_deg", s.median},
              {"gross_rate", s.gross_rate}};
}

json config_json(const RunInfo& info) {
  const EvalOptions& o = info.options;
  json c = {{"command", info.command},
            {"model", info.model},
            {"model_crc32", info.model_crc},
            {"baseline", info.baseline},
            {"baseline_crc32", info.baseline_crc},
            {"model_provenance", info.model_note},
            {"baseline_provenance", info.baseline_note},
            {"views_per_object", o.views_per_object},
            {"seed", o.seed},
            {"steps", o.steps},
            {"split", data::split_name(o.split)},
            {"depth_residual", {{"weight", o.depth_residual_weight}, {"clip", o.depth_residual_clip}}},
            {"sdf_weight", o.sdf_weight},
            {"default_top_k", o.default_top_k},
            {"default_rectify", o.default_rectify},
            {"default_perspective", o.default_perspective},
            {"default_completion_weight", o.default_completion_weight},
            {"default_depth_residual_weight", o.default_depth_residual_weight},
            {"default_refine_steps", o.default_refine_steps},
            {"default_refine_step_deg", o.default_refine_step_deg},
            {"default_refine_completed", o.default_refine_completed},
            {"default_retrieval_candidates", o.default_retrieval_candidates},
            {"default_top_k_separation_deg", o.default_top_k_separation_deg},
            {"default_shape_library", o.default_library_name},
            {"default_shape_library_exemplars", o.default_library ? o.default_library->count : 0},
            {"ortho", {{"render_res", o.render_res}, {"window", o.window}}},
            {"sensor",
             {{"width", o.sensor_params.width},
              {"height", o.sensor_params.height},
              {"fx", o.sensor_params.fx},
              {"fy", o.sensor_params.fy},
              {"cx", o.sensor_params.cx},
              {"cy", o.sensor_params.cy},
              {"fill", {o.sensor_params.fill_lo, o.sensor_params.fill_hi}},
              {"off_centre_fraction", o.sensor_params.off_centre_fraction},
              {"noise_mm_per_m2", o.sensor_params.noise_mm_per_m2},
              {"jitter_prob", o.sensor_params.jitter_prob},
              {"max_range_m", o.sensor_params.max_range_m}}},
            {"tracks", json::array()},
            {"objects", info.objects},
            {"skipped_objects", info.skipped},
            {"threads", info.threads},
            {"wall_s", info.wall_s}};
  if (o.ortho) c["tracks"].push_back("ortho");
  if (o.sensor) c["tracks"].push_back("sensor");
  return c;
}

// One track's aggregates: table rows, bins, per-object figures, curves.
json aggregate_json(const TrackAggregate& a) {
  json t;
  t["track"] = a.track;
  t["views"] = a.views;
  t["failed"] = a.failed;
  t["mle_mismatch_rate"] = a.mle_mismatch_rate;
  json rows = json::array();
  for (const auto& r : a.rows) {
    json jr{{"method", r.method}, {"key", r.key}, {"n", r.n_steps},
            {"runtime_median_s", r.runtime_median_s}};
    for (const auto& kv : r.per_class) jr["classes"][kv.first] = summary_json(kv.second);
    for (const auto& kv : r.per_source) jr["sources"][kv.first] = summary_json(kv.second);
    for (const auto& kv : r.per_family) jr["families"][kv.first] = summary_json(kv.second);
    for (const auto& kv : r.sym_per_class) jr["sym_classes"][kv.first] = summary_json(kv.second);
    rows.push_back(jr);
  }
  t["rows"] = rows;
  for (const auto& kv : a.bins)
    for (const auto& b : kv.second)
      t["bins"][kv.first].push_back(
          {{"method", b.method},
           {"n", b.n},
           {"azimuth", {{"4", b.az[0]}, {"8", b.az[1]}, {"12", b.az[2]}, {"24", b.az[3]}}},
           {"elevation", {{"4", b.el[0]}, {"6", b.el[1]}, {"12", b.el[2]}}}});
  t["objects"] = json::array();
  for (const auto& o : a.objects)
    t["objects"].push_back({{"object", o.object},
                            {"class", o.cls},
                            {"source", o.source},
                            {"family", o.family},
                            {"metric_size_m", o.metric_size_m},
                            {"views", o.views},
                            {"posterior_mean_deg", o.posterior_mean},
                            {"posterior_gross_rate", o.posterior_gross},
                            {"posterior_over_90_rate", o.posterior_flip},
                            {"known_shape_mean_deg", o.known_shape_mean},
                            {"mdn_oracle_mean_deg", o.mdn_oracle_mean},
                            {"symmetry", symmetry_json(o.sym)},
                            {"posterior_sym_mean_deg", o.posterior_sym_mean},
                            {"posterior_sym_gross_rate", o.posterior_sym_gross}});
  // Per class, source and family: objects, views, metric sizes.
  auto groups = [](const std::vector<GroupStats>& gs) {
    json arr = json::array();
    for (const auto& g : gs) {
      json x{{"name", g.name}, {"class", g.cls}, {"objects", g.objects},
             {"objects_unevaluated", g.objects_unevaluated}, {"views", g.views}, {"failed", g.failed}};
      auto range = [](double lo, double hi) { return lo < 0 ? json(nullptr) : json::array({lo, hi}); };
      x["metric_size_m"] = range(g.size_lo_m, g.size_hi_m);
      x["unevaluated_metric_size_m"] = range(g.unevaluated_size_lo_m, g.unevaluated_size_hi_m);
      arr.push_back(x);
    }
    return arr;
  };
  t["class_groups"] = groups(a.class_groups);
  for (const auto& kv : a.answers)
    t["answers"][kv.first] = {{"views", kv.second.views},
                              {"class_correct", kv.second.correct},
                              {"no_pose", kv.second.no_pose}};
  t["sources"] = groups(a.sources);
  t["families"] = groups(a.families);
  for (const auto& kv : a.curves)
    for (const auto& cv : kv.second)
      t["curves"][kv.first][curve_name(cv.first)] = {
          {"mean", cv.second.mean}, {"lo", cv.second.lo}, {"hi", cv.second.hi}};
  return t;
}

// One view's record: truth, sensor placement, errors and times per method, predictions.
json record_json(const ViewRecord& r) {
  json x{{"object", r.object}, {"class", r.cls},  {"track", r.track}, {"view", r.view},
         {"seed", r.seed},     {"ok", r.ok},      {"error", r.error}};
  if (!r.source.empty()) x["source"] = r.source;
  if (!r.family.empty()) x["family"] = r.family;
  x["truth"] = angles_json(r.truth);
  x["R_true"] = std::vector<float>(r.R_true, r.R_true + 9);
  if (r.track == "sensor")
    x["sensor"] = {{"distance_m", r.distance_m}, {"fill", r.fill}, {"off_centre", r.off_centre}};
  if (!r.ok) return x;
  json e, t;
  if (r.err_regression >= 0) {
    e["hbeo_regression"] = r.err_regression;
    t["hbeo_regression"] = r.time_regression;
  }
  if (r.err_mdn_mean_mirror >= 0) {
    e["mdn_mirror_point"] = r.err_mdn_mean_mirror;
    t["mdn_mirror_point"] = r.time_mdn_mean_mirror;
  }
  if (r.err_mdn_mean >= 0) {
    e["mdn_top_mean"] = r.err_mdn_mean;
    t["mdn_top_mean"] = r.time_mdn_mean;
  }
  for (int c = 0; c < kNumCurves; ++c) {
    if (r.curve[c].empty()) continue;
    for (int n : kRecordNs)
      if (n <= int(r.curve[c].size())) {
        e[curve_name(c)][std::to_string(n)] = r.curve[c][size_t(n - 1)];
        t[curve_name(c)][std::to_string(n)] = r.time[c][size_t(n - 1)];
      }
  }
  x["error_deg"] = e;
  x["time_s"] = t;
  if (!r.pred_cls.empty()) {
    x["predicted_class"] = r.pred_cls;
    x["predicted_class_no_pose"] = r.pred_no_pose;
    if (!r.exemplar.empty()) {
      x["exemplar"] = r.exemplar;
      x["exemplar_iou"] = r.exemplar_iou;
    }
  }
  x["sym_group"] = sym_group_name(r.sym.group);
  if (r.sym.group != SymGroup::kNone) {
    json se;
    if (r.sym_err_regression >= 0) se["hbeo_regression"] = r.sym_err_regression;
    if (r.sym_err_mdn_mean_mirror >= 0) se["mdn_mirror_point"] = r.sym_err_mdn_mean_mirror;
    if (r.sym_err_mdn_mean >= 0) se["mdn_top_mean"] = r.sym_err_mdn_mean;
    for (int c = 0; c < kNumCurves; ++c) {
      const int steps = int(r.sym_curve[c].size());
      for (int n = 1; n <= steps; ++n)
        if (sym_record_n(n, steps)) se[curve_name(c)][std::to_string(n)] = r.sym_curve[c][size_t(n - 1)];
    }
    x["sym_error_deg"] = se;
  }
  for (int p = 0; p < kNumPred; ++p)
    if (r.has_pred[p]) x["pred"][pred_name(p)] = angles_json(r.pred[p]);
  x["mle_mismatch_steps"] = r.mle_mismatch;
  return x;
}

}  // namespace

namespace {

bool write_text(const std::string& path, const std::string& text, std::string* error) {
  std::ofstream f(path);
  if (!f) {
    *error = "cannot write " + path;
    return false;
  }
  f << text;
  if (!f) {
    *error = "write failed: " + path;
    return false;
  }
  return true;
}

}  // namespace

// The JSON key of the row that runs hbeo::Options() (the estimator's
// defaults): its own row, "default".
std::string default_row_key() { return curve_name(kDefaultMap); }

bool write_summary_json(const std::string& path, const std::vector<TrackAggregate>& aggs,
                        std::string* error) {
  const std::string dkey = default_row_key();
  json rows = json::array();
  for (const auto& a : aggs)
    for (const auto& row : a.rows)
      for (const auto& kv : row.per_class) {
        json x;
        x["method"] = row.key == dkey ? row.method + " (default)" : row.method;
        x["key"] = row.key;
        x["default"] = row.key == dkey;
        x["n"] = row.n_steps;
        x["track"] = a.track;
        x["class"] = kv.first;
        x["views"] = kv.second.n;
        x["mean_deg"] = kv.second.mean;
        x["gross_rate"] = kv.second.gross_rate;
        auto sy = row.sym_per_class.find(kv.first);
        x["sym_mean_deg"] = sy == row.sym_per_class.end() ? json(nullptr) : json(sy->second.mean);
        x["sym_gross_rate"] = sy == row.sym_per_class.end() ? json(nullptr) : json(sy->second.gross_rate);
        x["runtime_median_s"] = row.runtime_median_s;
        rows.push_back(x);
      }
  json j;
  j["format"] = "hbeo-eval-summary-v1";
  j["rows"] = rows;
  return write_text(path, j.dump(1) + "\n", error);
}

bool write_json(const std::string& path, const RunInfo& info, const std::vector<ViewRecord>& recs,
                const std::vector<TrackAggregate>& aggs, std::string* error) {
  json j;
  j["format"] = "hbeo-eval-v1";
  j["config"] = config_json(info);
  json ja = json::array();
  for (const auto& a : aggs) ja.push_back(aggregate_json(a));
  j["aggregates"] = ja;
  json jr = json::array();
  for (const auto& r : recs) jr.push_back(record_json(r));
  j["records"] = jr;
  return write_text(path, j.dump(1) + "\n", error);
}

bool plot_error_vs_n(const TrackAggregate& a, int steps, const std::string& data_dir,
                     const std::string& fig_dir, std::string* png, std::string* error) {
  static const int kPlot[] = {kPosteriorMap, kLikelihood, kMeansFirstMap, kDepthResidualMap,
                              kUniformSdf, kUniformOracle, kMdnOracle, kKnownShapeMap,
                              kPerspectiveMap, kMirrorTtaMap};
  static const char* kTitle[] = {"HBEO-MDN Posterior", "HBEO-MDN Likelihood", "Posterior, means first",
                                 "Posterior + depth residual", "Random + SDF error",
                                 "Random + oracle", "MDN samples + oracle", "Posterior, known shape",
                                 "Posterior, perspective", "Posterior, test-time mirror"};
  static const char* kColor[] = {"#d62728", "#1f77b4", "#ff7f0e", "#9467bd", "#7f7f7f", "#bcbd22",
                                 "#17becf", "#2ca02c", "#8c564b", "#e377c2"};
  std::vector<std::string> classes;
  for (const auto& c : a.classes)
    if (c != "all" && c != kPaperClasses && a.curves.count(c)) classes.push_back(c);
  if (classes.empty()) {
    *error = "no curves for track " + a.track;
    return false;
  }
  std::ostringstream gp;
  *png = fig_dir + "/error_vs_n_" + a.track + ".png";
  const int cols = classes.size() > 1 ? 2 : 1, rows = int((classes.size() + 1) / 2);
  gp << "set terminal pngcairo size " << 640 * cols << "," << 500 * rows << " font 'Sans,10'\n"
     << "set output '" << *png << "'\n"
     << "set multiplot layout " << rows << "," << cols << " title 'Mean geodesic error against N ("
     << a.track << " track, 95% confidence bands)'\n"
     << "set xlabel 'N (samples)'\nset ylabel 'mean error (deg)'\nset key outside bottom center horizontal maxrows 3 font ',8'\n"
     << "set xrange [1:" << steps << "]\nset yrange [0:*]\nset grid\nset style fill transparent solid 0.15 noborder\n";
  for (const auto& c : classes) {
    const std::string dat = data_dir + "/curves_" + a.track + "_" + c + ".dat";
    std::ofstream f(dat);
    if (!f) {
      *error = "cannot write " + dat;
      return false;
    }
    f << "# N";
    for (int k : kPlot) f << " " << curve_name(k) << "_mean _lo _hi";
    f << "\n";
    const auto& cv = a.curves.at(c);
    for (int n = 1; n <= steps; ++n) {
      f << n;
      for (int k : kPlot) {
        auto it = cv.find(k);
        if (it == cv.end() || int(it->second.mean.size()) < n)
          f << " NaN NaN NaN";
        else
          f << " " << it->second.mean[n - 1] << " " << it->second.lo[n - 1] << " " << it->second.hi[n - 1];
      }
      f << "\n";
    }
    double hbeo = NAN;
    for (const auto& r : a.rows)
      if (r.key == "hbeo_regression" && r.per_class.count(c)) hbeo = r.per_class.at(c).mean;
    const int nv = (a.views.count(c) ? a.views.at(c) : 0) - (a.failed.count(c) ? a.failed.at(c) : 0);
    gp << "set title '" << c << " (" << nv << " views)'\n";
    gp << "plot ";
    for (size_t i = 0; i < sizeof kPlot / sizeof kPlot[0]; ++i) {
      const int col = 2 + 3 * int(i);
      gp << "'" << dat << "' u 1:" << col + 1 << ":" << col + 2 << " w filledcurves lc rgb '"
         << kColor[i] << "' notitle, '" << dat << "' u 1:" << col << " w l lw 2 lc rgb '"
         << kColor[i] << "' title '" << kTitle[i] << "', ";
    }
    if (!std::isnan(hbeo))
      gp << hbeo << " w l lw 2 dt 2 lc rgb '#2ca02c' title 'HBEO (regression)'";
    else
      gp << "NaN notitle";
    gp << "\n";
  }
  gp << "unset multiplot\n";
  const std::string script = data_dir + "/error_vs_n_" + a.track + ".gp";
  {
    std::ofstream f(script);
    f << gp.str();
    if (!f) {
      *error = "cannot write " + script;
      return false;
    }
  }
  const std::string cmd = "gnuplot '" + script + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    *error = "cannot run gnuplot";
    return false;
  }
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  if (rc != 0) {
    *error = "gnuplot failed: " + out;
    return false;
  }
  return true;
}

bool write_sdf_figure(const FigureExample& f, const std::string& path, std::string* error) {
  if (!f.valid) {
    *error = "no view qualified for the SDF figure";
    return false;
  }
  const int c = f.crop, s = 4, gap = 8, tile = c * s;
  const int W = 3 * tile + 4 * gap, H = 2 * tile + 3 * gap;
  std::vector<uint8_t> img(size_t(W) * H * 3, 255);
  float smax = 1e-6f;
  for (int j = 0; j < 3; ++j)
    for (float v : f.sdf[j]) smax = std::max(smax, std::fabs(v));
  for (int j = 0; j < 3; ++j)
    for (int row = 0; row < 2; ++row)
      for (int v = 0; v < c; ++v)
        for (int u = 0; u < c; ++u) {
          const int p = v * c + u;
          uint8_t rgb[3];
          if (row == 0) {  // depth: near bright, background black
            const float d = f.depth[j][p];
            const uint8_t g = f.mask[j][p] ? uint8_t(std::lround(255.0 * std::max(0.15, 1.0 - 0.85 * std::min(1.0f, std::max(0.0f, d))))) : 0;
            rgb[0] = rgb[1] = rgb[2] = g;
          } else {  // SDF: blue inside (negative), red outside, white on the contour
            const float t = f.sdf[j][p] / smax;
            const uint8_t k = uint8_t(std::lround(255.0 * (1.0 - std::min(1.0f, std::fabs(t)))));
            rgb[0] = t > 0 ? 255 : k;
            rgb[1] = k;
            rgb[2] = t > 0 ? k : 255;
          }
          for (int dy = 0; dy < s; ++dy)
            for (int dx = 0; dx < s; ++dx) {
              const int x = gap + j * (tile + gap) + u * s + dx;
              const int y = gap + row * (tile + gap) + v * s + dy;
              std::copy(rgb, rgb + 3, &img[(size_t(y) * W + x) * 3]);
            }
        }
  if (!stbi_write_png(path.c_str(), W, H, 3, img.data(), W * 3)) {
    *error = "cannot write " + path;
    return false;
  }
  return true;
}

}  // namespace hbeo::eval
