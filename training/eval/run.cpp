#include "run.h"

#include <algorithm>
#include <atomic>
#include <map>
#include <set>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

namespace hbeo::eval {

namespace {

struct Progress {
  int total = 0, done = 0;
  bool enabled = true;
  std::mutex mu;  // the workers tick from their threads
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now(), last{};
  void add(int n) {
    std::lock_guard<std::mutex> lock(mu);
    done += n;
  }
  static void tick(void* ctx) {
    auto* p = static_cast<Progress*>(ctx);
    std::lock_guard<std::mutex> lock(p->mu);
    ++p->done;
    if (!p->enabled) return;
    const auto now = std::chrono::steady_clock::now();
    if (p->done < p->total && now - p->last < std::chrono::milliseconds(500)) return;
    p->last = now;
    const double el = std::chrono::duration<double>(now - p->start).count();
    const double rate = el > 0 ? p->done / el : 0.0;
    const double eta = rate > 0 ? (p->total - p->done) / rate : 0.0;
    const int width = 30, fill = p->total ? width * p->done / p->total : width;
    std::fprintf(stderr, "\r[%.*s%*s] %d/%d views  %.2f views/s  elapsed %dm%02ds  ETA %dm%02ds ",
                 fill, "##############################", width - fill, "", p->done, p->total,
                 rate, int(el) / 60, int(el) % 60, int(eta) / 60, int(eta) % 60);
    if (p->done >= p->total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
};

}  // namespace

bool load_eval_objects(const std::string& manifest, const std::string& cache, data::Split split,
                       const std::vector<std::string>& classes, LoadedObjects* out, std::string* error) {
  std::vector<data::ManifestEntry> entries;
  if (!data::read_manifest(manifest, &entries, error)) return false;
  if (!classes.empty()) {
    std::vector<std::string> known = classes;
    for (const auto& c : data::standard_classes())
      if (std::find(known.begin(), known.end(), c) == known.end()) known.push_back(c);
    if (!data::resolve_classes(&entries, known, &out->notes, error)) return false;
  }
  const std::string base = manifest_dir(manifest);
  const std::set<std::string> want(classes.begin(), classes.end());
  std::map<std::string, int> other;
  for (const auto& e : entries) {
    if (e.split != split) continue;
    if (!want.empty() && !want.count(e.cls)) {
      other[e.cls]++;
      continue;
    }
    EvalObject o;
    std::string err;
    if (!load_object(e, cache, base, &o, &err)) {
      out->skipped.push_back(e.name + ": " + err);
      continue;
    }
    std::string warning;
    out->sizes.push_back(data::size_report(e, o.metric_scale, &warning));
    if (!warning.empty()) out->warnings.push_back(warning);
    out->objects.push_back(std::move(o));
  }
  if (!other.empty()) {
    std::string l;
    int n = 0;
    for (const auto& kv : other) {
      l += (l.empty() ? "" : ", ") + kv.first + " " + std::to_string(kv.second);
      n += kv.second;
    }
    out->notes.push_back(manifest + ": " + std::to_string(n) + " " +
                         data::split_name(split) + (n == 1 ? " row" : " rows") + " of classes not evaluated left out (" + l + "; --classes names the classes)");
  }
  return true;
}

bool run_evaluation(RunConfig cfg, const std::vector<EvalObject>& objects, std::string* error) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(cfg.out_dir, ec);
  if (cfg.fig_dir.empty()) cfg.fig_dir = cfg.out_dir + "/figures";
  fs::create_directories(cfg.fig_dir, ec);
  if (ec) {
    *error = "cannot create " + cfg.fig_dir + ": " + ec.message();
    return false;
  }
  Progress prog;
  prog.enabled = cfg.options.progress;
  const int views_per_obj = cfg.options.views_per_object * (int(cfg.options.ortho) + int(cfg.options.sensor));
  prog.total = int(objects.size()) * views_per_obj;
  // One evaluator (estimators, arenas) per worker; the workers take objects
  // in index order, and the records are put back in that order, so the
  // output does not depend on the number of threads (times aside).
  const int nthreads = std::max(1, std::min(cfg.threads, int(objects.size())));
  std::vector<std::unique_ptr<Evaluator>> evs;
  for (int t = 0; t < nthreads; ++t) {
    evs.push_back(std::make_unique<Evaluator>(cfg.mdn, cfg.regression, cfg.options));
    if (!evs.back()->init(error)) return false;
    evs.back()->on_view = &Progress::tick;
    evs.back()->on_view_ctx = &prog;
  }
  std::vector<std::vector<ViewRecord>> per_object(objects.size());
  std::vector<std::string> object_error(objects.size());
  std::vector<char> object_ok(objects.size(), 1);
  std::atomic<size_t> next{0};
  auto work = [&](Evaluator* ev) {
    for (size_t i = next++; i < objects.size(); i = next++) {
      if (!ev->evaluate_object(objects[i], int(i), &per_object[i], &object_error[i])) {
        object_ok[i] = 0;
        prog.add(views_per_obj);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < nthreads; ++t) pool.emplace_back(work, evs[size_t(t)].get());
  work(evs[0].get());
  for (auto& th : pool) th.join();
  std::vector<ViewRecord> recs;
  for (size_t i = 0; i < objects.size(); ++i) {
    if (!object_ok[i]) cfg.info.skipped.push_back(objects[i].name + ": " + object_error[i]);
    for (auto& r : per_object[i]) {  // the groups beside the class (aggregate)
      r.source = objects[i].source;
      r.family = objects[i].family;
      r.metric_size_m = objects[i].metric_scale;
    }
    recs.insert(recs.end(), std::make_move_iterator(per_object[i].begin()),
                std::make_move_iterator(per_object[i].end()));
  }
  // Figure 2: the lowest MAP error over all workers, the earliest view on ties
  // (what one worker going through the objects in order would keep).
  const FigureExample* fig = &evs[0]->figure();
  for (const auto& ev : evs) {
    const FigureExample& f = ev->figure();
    if (!f.valid) continue;
    if (!fig->valid || f.good_err < fig->good_err ||
        (f.good_err == fig->good_err &&
         std::make_pair(f.object_index, f.view) < std::make_pair(fig->object_index, fig->view)))
      fig = &f;
  }
  std::vector<TrackAggregate> aggs;
  if (cfg.options.ortho) aggs.push_back(aggregate(recs, "ortho", cfg.options.steps));
  if (cfg.options.sensor) aggs.push_back(aggregate(recs, "sensor", cfg.options.steps));
  cfg.info.options = cfg.options;
  cfg.info.objects = int(objects.size());
  cfg.info.threads = nthreads;

  std::vector<std::string> figs_rel;
  for (const auto& a : aggs) {
    std::string png, err;
    if (cfg.plots && plot_error_vs_n(a, cfg.options.steps, cfg.out_dir, cfg.fig_dir, &png, &err)) {
      figs_rel.push_back((cfg.fig_rel.empty() ? cfg.fig_dir : cfg.fig_rel) + "/" +
                         fs::path(png).filename().string());
    } else {
      if (cfg.plots) std::fprintf(stderr, "hbeo-eval: figure 3 (%s): %s\n", a.track.c_str(), err.c_str());
      figs_rel.push_back("");
    }
  }
  std::string fig2;
  {
    std::string err;
    const std::string p = cfg.fig_dir + "/sdf_example.png";
    if (write_sdf_figure(*fig, p, &err))
      fig2 = (cfg.fig_rel.empty() ? cfg.fig_dir : cfg.fig_rel) + "/sdf_example.png";
    else
      std::fprintf(stderr, "hbeo-eval: figure 2: %s\n", err.c_str());
  }
  cfg.info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!write_json(cfg.out_dir + "/eval.json", cfg.info, recs, aggs, error)) return false;
  if (!cfg.results_md.empty()) {
    const std::string md = results_markdown(cfg.info, aggs, figs_rel, *fig, fig2);
    if (!merge_results(cfg.results_md, md, error)) return false;
    // The machine-readable summary of the same rows, beside the markdown.
    const fs::path sdir = fs::path(cfg.results_md).parent_path() / "results";
    std::error_code sec;
    fs::create_directories(sdir, sec);
    if (!write_summary_json((sdir / "summary.json").string(), aggs, error)) return false;
  }
  return true;
}

}  // namespace hbeo::eval
