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

}  // namespace

bool write_json(const std::string& path, const RunInfo& info, const std::vector<ViewRecord>& recs,
                const std::vector<TrackAggregate>& aggs, std::string* error) {
  json j;
  const EvalOptions& o = info.options;
  j["format"] = "hbeo-eval-v1";
  j["config"] = {{"command", info.command},
                 {"model", info.model},
                 {"model_crc32", info.model_crc},
                 {"baseline", info.baseline},
                 {"baseline_crc32", info.baseline_crc},
                 {"model_provenance", info.model_note},
                 {"baseline_provenance", info.baseline_note},
                 {"views_per_object", o.views_per_object},
                 {"seed", o.seed},
                 {"steps", o.steps},
                 {"split", o.split == data::Split::kVal ? "val" : "test"},
                 {"depth_residual", {{"weight", o.depth_residual_weight}, {"clip", o.depth_residual_clip}}},
                 {"sdf_weight", o.sdf_weight},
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
  if (o.ortho) j["config"]["tracks"].push_back("ortho");
  if (o.sensor) j["config"]["tracks"].push_back("sensor");

  json ja = json::array();
  for (const auto& a : aggs) {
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
                              {"views", o.views},
                              {"posterior_mean_deg", o.posterior_mean},
                              {"posterior_gross_rate", o.posterior_gross},
                              {"posterior_over_90_rate", o.posterior_flip},
                              {"known_shape_mean_deg", o.known_shape_mean},
                              {"mdn_oracle_mean_deg", o.mdn_oracle_mean}});
    for (const auto& kv : a.curves)
      for (const auto& cv : kv.second)
        t["curves"][kv.first][curve_name(cv.first)] = {
            {"mean", cv.second.mean}, {"lo", cv.second.lo}, {"hi", cv.second.hi}};
    ja.push_back(t);
  }
  j["aggregates"] = ja;

  json jr = json::array();
  for (const auto& r : recs) {
    json x{{"object", r.object}, {"class", r.cls},  {"track", r.track}, {"view", r.view},
           {"seed", r.seed},     {"ok", r.ok},      {"error", r.error}};
    x["truth"] = angles_json(r.truth);
    x["R_true"] = std::vector<float>(r.R_true, r.R_true + 9);
    if (r.track == "sensor")
      x["sensor"] = {{"distance_m", r.distance_m}, {"fill", r.fill}, {"off_centre", r.off_centre}};
    if (r.ok) {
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
      for (int p = 0; p < kNumPred; ++p)
        if (r.has_pred[p]) x["pred"][pred_name(p)] = angles_json(r.pred[p]);
      x["mle_mismatch_steps"] = r.mle_mismatch;
    }
    jr.push_back(x);
  }
  j["records"] = jr;
  std::ofstream f(path);
  if (!f) {
    *error = "cannot write " + path;
    return false;
  }
  f << j.dump(1) << "\n";
  if (!f) {
    *error = "write failed: " + path;
    return false;
  }
  return true;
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
    if (c != "all" && a.curves.count(c)) classes.push_back(c);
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

std::string results_markdown(const RunInfo& info, const std::vector<TrackAggregate>& aggs,
                             const std::vector<std::string>& figs, const FigureExample& fig,
                             const std::string& fig2) {
  std::ostringstream md;
  const EvalOptions& o = info.options;
  md << "## Evaluation (hbeo-eval)\n\n"
     << "Made by `scripts/eval --views " << o.views_per_object << " --seed " << o.seed
     << "`, which builds hbeo-eval and runs:\n\n    "
     << info.command << "\n\n"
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
     << (o.split == data::Split::kVal ? " validation objects (the manifest's val split), "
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
     << " crop widths; silhouette weight w = " << fmt("%g", o.sdf_weight) << ".\n\n";
  if (!info.skipped.empty()) {
    md << "Objects that failed to load (left out):\n\n";
    for (const auto& s : info.skipped) md << "- " << s << "\n";
    md << "\n";
  }
  for (size_t ti = 0; ti < aggs.size(); ++ti) {
    const TrackAggregate& a = aggs[ti];
    if (a.track == "ortho")
      md << "### Orthographic track (the training renderer and view distribution)\n\n";
    else
      md << "### Sensor track (metric size, 640×480 pinhole fx = fy = 525, σ = "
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
    for (int table = 0; table < 2; ++table) {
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
          if (it == r.per_class.end()) {
            md << " — |";
            continue;
          }
          const Summary& s = it->second;
          if (table == 0) {
            md << " " << fmt("%.2f", s.mean);
            if (!std::isnan(s.ci95)) md << " ± " << fmt("%.2f", s.ci95);
          } else {
            md << " " << fmt("%.1f %%", 100.0 * s.gross_rate);
          }
          const double pv = paper_value(pr, c, table == 1);
          if (!std::isnan(pv)) md << (table == 0 ? fmt(" *(paper: %.2f)*", pv) : fmt(" *(paper: %.2f %%)*", pv));
          md << " |";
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
            "same views), ours are rendered held-out chairs.\n\n";
    }
    if (!a.objects.empty()) {
      constexpr int kShow = 3;
      md << "**Hardest objects** (HBEO-MDN Posterior, N = " << o.steps << "; per class the " << kShow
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
      md << "\nMean and the known-shape and oracle columns in degrees. A high > 90° share means "
            "the estimate often takes a flipped pose (end for end, or upside down) whose "
            "silhouette matches the input's; a low oracle with a high mean is a verifier failure, "
            "a high oracle a mixture that missed the pose.\n\n";
    }
    if (ti < figs.size() && !figs[ti].empty())
      md << "![mean error against N, " << a.track << "](" << figs[ti] << ")\n\n"
         << "Mean error against the number of samples N (like the paper's figure 3), shaded: 95 % "
            "confidence band of the mean; one posterior run of " << o.steps
         << " steps gives the whole curve (best-so-far after each step).\n\n";
    if (a.track == "sensor")
      md << "Pose compared in the camera frame; the runtime maps the crop's pose back through "
            "the ray rotation of the crop centre. Distances put the object's height at 30–80 % of "
            "the image (pushed back where its width would not fit), half the views off-centre; "
            "objects that cannot be seen within " << o.sensor_params.max_range_m
         << " m are not evaluated (at metric size the airplanes need tens of metres, beyond a "
            "depth camera's range and the uint16 millimetre format).\n\n";
    md << fmt("Likelihood-mode run against the MLE of the posterior run: %.4f of the steps "
              "picked a different sample (0 expected: both take the highest density over the "
              "same draws).\n\n", a.mle_mismatch_rate);
  }
  if (fig.valid && !fig2.empty())
    md << "![input and candidates: depth and SDF](" << fig2 << ")\n\n"
       << "Like the paper's figure 2: a " << fig.cls << " (" << fig.object << ", view " << fig.view
       << "). Columns: the input crop, the MAP candidate (" << fmt("%.1f", fig.good_err)
       << "° off), the worst of the drawn samples (" << fmt("%.1f", fig.poor_err)
       << "° off), each raycast from the predicted shape. Top: depth (near = bright); bottom: "
          "SDF of the silhouette (blue inside, red outside, one colour scale). The good "
          "candidate's SDF matches the input's; the poor one's does not (paper eq. 7).\n\n";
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
