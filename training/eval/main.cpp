// hbeo-eval: the paper's tables and figures on held-out objects, through the
// runtime (hbeo::Estimator), from a manifest, a package cache and .hbw models.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "codegen.h"
#include "library.h"
#include "run.h"
#include "weights_file.h"

namespace {

// The file's own CRC-32 (its last four bytes, docs/weights-format.md) names
// the model in the report.
bool load(const std::string& path, const std::string& name,
          std::unique_ptr<hbeo::codegen::LoadedModel>* out, unsigned* crc, std::string* note,
          std::string* err) {
  hbeo::codegen::WeightsFile wf;
  if (!hbeo::codegen::read_weights(path, &wf, err)) return false;
  // Training provenance (hbeo-train export), so a table says what made its model.
  note->clear();
  for (const char* k : {"train.note", "train.epochs", "train.wall_s", "train.seed", "train.dataset_checksum"})
    if (const std::string* v = wf.get(k)) *note += std::string(note->empty() ? "" : ", ") + k + "=" + *v;
  if (note->empty()) *note = "no training provenance: an untrained (random) model";
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  unsigned char b[4] = {0, 0, 0, 0};
  if (f && f.tellg() >= 4) {
    f.seekg(-4, std::ios::end);
    f.read(reinterpret_cast<char*>(b), 4);
  }
  *crc = unsigned(b[0]) | unsigned(b[1]) << 8 | unsigned(b[2]) << 16 | unsigned(b[3]) << 24;
  *out = std::make_unique<hbeo::codegen::LoadedModel>();
  return hbeo::codegen::load_model(wf, name, out->get(), err);
}

std::string quote(const std::string& s) {
  if (s.find_first_of(" \t'\"$") == std::string::npos) return s;
  return "'" + s + "'";
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  CLI::App app{"hbeo-eval: orientation error tables and figures of HBEO / HBEO-MDN on the "
               "manifest's test objects, through hbeo::Estimator"};
  std::string manifest, cache, model, baseline, out, results, track = "both", figures;
  std::vector<std::string> classes;
  hbeo::eval::EvalOptions o;
  bool quiet = false, no_plots = false;
  app.add_option("--manifest", manifest, "object manifest (training/manifest/*.tsv)")->required();
  app.add_option("--cache", cache, "package cache of hbeo-data fetch");
  app.add_option("--model", model, "MDN model (.hbw)")->required();
  app.add_option("--baseline", baseline, "regression (HBEO) model (.hbw); its rows are left out without it");
  app.add_option("--views-per-object", o.views_per_object, "views per object and track")->capture_default_str();
  app.add_option("--seed", o.seed, "seed of views, noise and sampling")->capture_default_str();
  app.add_option("--steps", o.steps, "anytime budget (largest N)")->capture_default_str();
  app.add_option("--out", out, "output folder (eval.json, curve data)")->required();
  app.add_option("--track", track, "ortho, sensor or both")->check(CLI::IsMember({"ortho", "sensor", "both"}))->capture_default_str();
  app.add_option("--results", results, "markdown file whose eval section is rewritten (docs/RESULTS.md)");
  app.add_option("--figures", figures, "folder of the PNG figures (default: next to --results in figures/, else OUT/figures)");
  app.add_option("--classes", classes, "classes to evaluate (default: the model's classes)")->delimiter(',');
  app.add_option("--max-range", o.sensor_params.max_range_m, "sensor track: farthest object distance (m)")->capture_default_str();
  app.add_option("--noise", o.sensor_params.noise_mm_per_m2, "sensor track: depth sigma in mm per m^2")->capture_default_str();
  std::string split = "test";
  app.add_option("--split", split,
                 "manifest split to evaluate: test (the report), val (to choose options) or train (only for a "
                 "manifest of objects the model never saw, e.g. training/manifest/hbeo-v1-more.tsv for the "
                 "committed model: an independent set)")
      ->check(CLI::IsMember({"test", "val", "train"}))->capture_default_str();
  app.add_option("--depth-residual-weight", o.depth_residual_weight,
                 "weight w of the depth-residual ablation row")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--depth-residual-clip", o.depth_residual_clip,
                 "clip of the depth-residual ablation row (crop widths)")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--sdf-weight", o.sdf_weight,
                 "silhouette weight w of the sdf-weight ablation row (1: the paper)")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--default-top-k", o.default_top_k,
                 "top k of the default rows, which their completion phase re-ranks (Options()'s own: the "
                 "defaults)")->check(CLI::Range(1, hbeo::kMaxTopK))->capture_default_str();
  app.add_option("--default-rectify", o.default_rectify,
                 "rectification of the default rows (true/false; Options()'s own: the defaults)")
      ->capture_default_str();
  app.add_option("--default-perspective", o.default_perspective,
                 "perspective verifier of the default rows (true/false; Options()'s own: the defaults)")
      ->capture_default_str();
  app.add_option("--default-depth-residual-weight", o.default_depth_residual_weight,
                 "depth-residual weight of the default rows (Options()'s own: the defaults)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--default-completion-weight", o.default_completion_weight,
                 "completion weight of the default rows (0: re-rank by the residual alone; Options()'s own: the "
                 "defaults)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--default-refine-steps", o.default_refine_steps,
                 "refinement steps of the default rows (0: off; Options()'s own: the defaults)")
      ->check(CLI::Range(0, hbeo::kMaxRefineSteps))
      ->capture_default_str();
  app.add_option("--default-refine-step-deg", o.default_refine_step_deg,
                 "first refinement step of the default rows, degrees (Options()'s own: the defaults)")
      ->check(CLI::Range(0.001, 45.0))
      ->capture_default_str();
  app.add_option("--default-refine-completed", o.default_refine_completed,
                 "refinement of the default rows against the MAP's completed shape (true/false; Options()'s own: "
                 "the defaults)")
      ->capture_default_str();
  int threads = 1;
  app.add_option("--default-retrieval-candidates", o.default_retrieval_candidates,
                 "exemplars the default rows' shape retrieval tries (Options()'s own: the defaults)")
      ->capture_default_str();
  app.add_option("--default-top-k-separation", o.default_top_k_separation_deg,
                 "top-k separation of the default rows, degrees (hbeo::Options::top_k_separation_deg; Options()'s "
                 "own: the defaults)")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  std::string library_split;
  app.add_option("--default-shape-library", library_split,
                 "shape library of the default row (hbeo::Estimator::set_shape_library): 'train' voxelizes the "
                 "manifest's train objects of the evaluated classes; 'evaluated' the objects evaluated themselves "
                 "(a caller's catalogue that holds the object); default: none, as Options()")
      ->check(CLI::IsMember({"train", "evaluated"}));
  app.add_option("--threads", threads, "worker threads, one object each at a time; the results do not depend on it")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress bar");
  app.add_flag("--no-plots", no_plots, "skip gnuplot");
  CLI11_PARSE(app, argc, argv);

  std::ostringstream cmd;
  cmd << "hbeo-eval";
  for (int i = 1; i < argc; ++i) cmd << " " << quote(argv[i]);

  std::string err;
  std::unique_ptr<hbeo::codegen::LoadedModel> mdn, reg;
  unsigned mdn_crc = 0, reg_crc = 0;
  std::string mdn_note, reg_note;
  if (!load(model, "mdn", &mdn, &mdn_crc, &mdn_note, &err)) {
    std::fprintf(stderr, "hbeo-eval: %s: %s\n", model.c_str(), err.c_str());
    return 1;
  }
  if (!baseline.empty() && !load(baseline, "regression", &reg, &reg_crc, &reg_note, &err)) {
    std::fprintf(stderr, "hbeo-eval: %s: %s\n", baseline.c_str(), err.c_str());
    return 1;
  }
  if (classes.empty())
    for (int i = 0; i < mdn->desc.n_classes; ++i) classes.push_back(mdn->desc.class_names[i]);

  hbeo::data::parse_split(split, &o.split);  // one of the three: checked by --split's IsMember
  hbeo::eval::LoadedObjects loaded;
  if (!hbeo::eval::load_eval_objects(manifest, cache, o.split, classes, &loaded, &err)) {
    std::fprintf(stderr, "hbeo-eval: %s\n", err.c_str());
    return 1;
  }
  const std::vector<hbeo::eval::EvalObject>& objects = loaded.objects;
  const std::vector<std::string>& skipped = loaded.skipped;
  for (const auto& s : loaded.notes) std::fprintf(stderr, "hbeo-eval: note: %s\n", s.c_str());
  for (const auto& s : skipped) std::fprintf(stderr, "hbeo-eval: skipped %s\n", s.c_str());
  if (!quiet)
    for (const auto& s : loaded.sizes) std::fprintf(stderr, "hbeo-eval: %s\n", s.c_str());
  for (const auto& s : loaded.warnings) std::fprintf(stderr, "hbeo-eval: warning: %s\n", s.c_str());
  if (objects.empty()) {
    std::fprintf(stderr, "hbeo-eval: no %s object of the classes asked for in %s\n", split.c_str(), manifest.c_str());
    return 1;
  }
  hbeo::eval::OwnedShapeLibrary library;
  if (!library_split.empty()) {
    hbeo::eval::LoadedObjects train;
    if (library_split == "train" &&
        !hbeo::eval::load_eval_objects(manifest, cache, hbeo::data::Split::kTrain, classes, &train, &err)) {
      std::fprintf(stderr, "hbeo-eval: shape library: %s\n", err.c_str());
      return 1;
    }
    std::vector<std::string> left_out;
    if (!hbeo::eval::build_shape_library(library_split == "train" ? train.objects : objects, mdn->desc, &library,
                                         &left_out, &err)) {
      std::fprintf(stderr, "hbeo-eval: %s\n", err.c_str());
      return 1;
    }
    for (const auto& s : left_out) std::fprintf(stderr, "hbeo-eval: shape library: left out %s\n", s.c_str());
    std::fprintf(stderr, "hbeo-eval: shape library: %d %s exemplars\n", library.lib.count, library_split.c_str());
    o.default_library = &library.lib;
    o.default_library_names = &library.names;
    o.default_library_name =
        library_split == "train" ? manifest + " train" : "the evaluated " + split + " objects";
  }
  o.ortho = track != "sensor";
  o.sensor = track != "ortho";
  o.progress = !quiet;

  hbeo::eval::RunConfig cfg;
  cfg.options = o;
  cfg.mdn = &mdn->desc;
  cfg.regression = reg ? &reg->desc : nullptr;
  cfg.out_dir = out;
  cfg.results_md = results;
  cfg.plots = !no_plots;
  cfg.threads = threads;
  if (!figures.empty()) {
    cfg.fig_dir = figures;
  } else if (!results.empty()) {
    cfg.fig_dir = (fs::path(results).parent_path() / "figures").string();
    if (fs::path(results).parent_path().empty()) cfg.fig_dir = "figures";
  }
  if (!results.empty() && !cfg.fig_dir.empty()) {
    std::error_code ec;
    fs::create_directories(cfg.fig_dir, ec);
    const fs::path base = fs::absolute(fs::path(results)).parent_path();
    cfg.fig_rel = fs::relative(fs::absolute(cfg.fig_dir), base, ec).string();
  }
  cfg.info.command = cmd.str();
  // scripts/eval names itself, so RESULTS says which command a reader reruns.
  if (const char* w = std::getenv("HBEO_EVAL_WRAPPER")) cfg.info.wrapper = w;
  cfg.info.model = model;
  cfg.info.baseline = baseline;
  cfg.info.model_crc = mdn_crc;
  cfg.info.baseline_crc = reg_crc;
  cfg.info.model_note = mdn_note;
  cfg.info.baseline_note = reg_note;
  cfg.info.skipped = skipped;
  std::fprintf(stderr, "hbeo-eval: %zu %s objects, %d views each per track, tracks:%s%s\n",
               objects.size(), split.c_str(), o.views_per_object, o.ortho ? " ortho" : "", o.sensor ? " sensor" : "");
  if (!hbeo::eval::run_evaluation(cfg, objects, &err)) {
    std::fprintf(stderr, "hbeo-eval: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "hbeo-eval: wrote %s/eval.json%s%s\n", out.c_str(),
               results.empty() ? "" : " and ", results.c_str());
  return 0;
}
