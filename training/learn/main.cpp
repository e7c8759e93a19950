// hbeo-train: subspace | fit | export | import (docs/training.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <map>
#include <fstream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "fit.h"
#include "fit_state.h"
#include "import.h"
#include "subspace.h"

namespace {

using namespace hbeo;

bool load_dataset(const std::string& path, data::Dataset* ds) {
#ifdef HBEO_HAVE_TRAINING_DATA
  std::string err;
  if (!data::read_dataset(path, ds, &err)) {
    std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
    return false;
  }
  return true;
#else
  (void)ds;
  std::fprintf(stderr, "hbeo-train: built without hbeo_training_data, cannot read %s\n", path.c_str());
  return false;
#endif
}

// The dataset file ends with its own FNV-1a 64 (dataset.h): that is its checksum.
std::string dataset_checksum(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f || f.tellg() < 8) return "unknown";
  f.seekg(-8, std::ios::end);
  uint64_t h = 0;
  f.read(reinterpret_cast<char*>(&h), 8);
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", (unsigned long long)h);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // The fit frees and reallocates its large per-batch tensors. With glibc's
  // default thresholds each is a fresh mmap, and re-touching it page-faults:
  // measured on the 2-core build VM, ~56 000 faults/s, a third of the time in
  // the kernel and 246 img/s; kept on the heap, no faults and ~730 img/s
  // (docs/training.md). Same bits either way.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 256 << 20);
#endif
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"hbeo-train: shape subspace (VBPCA), CNN training (libtorch), .hbw export"};
  app.require_subcommand(1);

  auto* sub = app.add_subcommand("subspace", "per-class VBPCA + combined SVD basis");
  std::string s_dataset, s_out;
  learn::SubspaceOptions so;
  sub->add_option("--dataset", s_dataset, "dataset file (hbeo-data build)")->required();
  sub->add_option("--out", s_out, "subspace file to write")->required();
  sub->add_option("--dim", so.dim, "basis dimension d");
  sub->add_option("--per-class-dim", so.per_class_dim, "VBPCA latent dimension q per class (0: ceil(d/m)-1)");
  sub->add_option("--max-iters", so.max_iters, "VBPCA iteration cap");

  auto* fit = app.add_subcommand("fit", "train the network");
  std::string f_dataset, f_sub, f_out, f_head = "mdn", f_channels = "16,32,64,128,64";
  learn::FitOptions fo;
  fit->add_option("--dataset", f_dataset)->required();
  fit->add_option("--subspace", f_sub)->required();
  fit->add_option("--head", f_head, "mdn | regression");
  fit->add_option("--out", f_out, "run directory (checkpoints, state, model.hbw)")->required();
  fit->add_option("--epochs", fo.epochs);
  fit->add_option("--batch", fo.batch);
  fit->add_option("--threads", fo.threads);
  fit->add_option("--seed", fo.seed);
  fit->add_option("--minutes", fo.minutes, "wall-clock budget; stops after a checkpoint");
  fit->add_option("--views-per-epoch", fo.views_per_epoch, "0: all training views");
  fit->add_option("--val-views", fo.val_views);
  fit->add_option("--lr", fo.lr);
  fit->add_option("--lr-final", fo.lr_final, "linear schedule from --lr to this over the epochs (default: constant)");
  fit->add_option("--lambda-pose", fo.lambda_p, "weight of the pose term (paper eq. 6)");
  fit->add_option("--lambda-shape", fo.lambda_s, "weight of the shape term");
  fit->add_option("--lambda-class", fo.lambda_c, "weight of the class term");
  fit->add_option("--shape-loss", fo.shape_loss, "standardised | voxel (weights by coefficient variance)");
  fit->add_option("--mirror", fo.mirror, "share of samples seen mirrored (0..1; training/learn/mirror.h)");
  fit->add_option("--real-weight", fo.real_weight, "each real training view counts this many times in the epoch's pool (1..100)");
  fit->add_option("--init-from", fo.init_from, "start from this run directory's weights (fresh optimiser)");
  std::string f_classes;
  fit->add_option("--classes", f_classes,
                  "train on these of the dataset's classes only, e.g. car,airplane,sofa,chair (default: all); "
                  "--init-from may name a run of more classes");
  fit->add_option("--channels", f_channels, "conv widths (default network: 16,32,64,128,64)");
  fit->add_option("--fc", fo.fc);
  fit->add_flag("--resume", fo.resume, "continue from the run directory's last checkpoint");

  auto* exp = app.add_subcommand("export", "write the .hbw file of a run");
  std::string e_run, e_sub, e_out;
  exp->add_option("--run", e_run, "run directory of hbeo-train fit")->required();
  exp->add_option("--subspace", e_sub)->required();
  exp->add_option("--out", e_out, ".hbw file")->required();
  float e_threshold = 0.5f;
  exp->add_option("--shape-threshold", e_threshold,
                  "occupancy threshold of the decoded shape (the verifier's voxels)")
      ->check(CLI::Range(0.01f, 0.99f))->capture_default_str();
  std::string e_pose;
  exp->add_option("--pose-classes", e_pose,
                  "the classes the runtime gives a pose for, e.g. car,airplane,sofa,chair; an object of "
                  "another class gets its class and Status::kPoseUnsupported (default: every class)");

  auto* imp = app.add_subcommand("import", "a .hbw file back into a run directory, for fit --init-from");
  std::string i_hbw, i_dataset, i_out;
  learn::ImportOptions io;
  imp->add_option("--hbw", i_hbw, ".hbw file (hbeo-train export)")->required();
  imp->add_option("--dataset", i_dataset, "the dataset the fine-tune will train on")->required();
  imp->add_option("--out", i_out, "run directory to write (state.txt, checkpoint.pt, subspace.hbs)")->required();
  imp->add_option("--calib-views", io.calib_views, "training views for the BatchNorm statistics")
      ->check(CLI::Range(1, 1 << 20))->capture_default_str();

  auto* val = app.add_subcommand("validate", "a run's network on the dataset's val views, per class and kind");
  std::string v_run, v_dataset, v_sub;
  int v_views = 2000;
  val->add_option("--run", v_run, "run directory of hbeo-train fit")->required();
  val->add_option("--dataset", v_dataset)->required();
  val->add_option("--subspace", v_sub)->required();
  val->add_option("--views", v_views, "at most this many views per class and kind, evenly strided")
      ->check(CLI::Range(1, 1 << 24))->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  std::string err;

  if (*sub) {
    data::Dataset ds;
    if (!load_dataset(s_dataset, &ds)) return 1;
    std::vector<learn::ClassReport> rep;
    const learn::Subspace s = learn::build_subspace(ds, so, &rep);
    if (!learn::save_subspace(s_out, s, &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::printf("subspace: d=%d over %d^3 voxels, written to %s\n", s.dim, s.grid, s_out.c_str());
    std::printf("%-12s %6s %6s %6s %5s |", "class", "train", "heldout", "active", "iters");
    if (!rep.empty())
      for (int k : rep[0].dims) std::printf(" IoU@%d f32 / s8 |", k);
    std::printf("\n");
    for (const auto& r : rep) {
      std::printf("%-12s %6d %6d %6d %5d |", r.name.c_str(), r.train_objects, r.heldout_objects,
                  r.active_components, r.vbpca_iters);
      for (size_t t = 0; t < r.dims.size(); ++t) std::printf("  %.3f / %.3f   |", r.iou_f32[t], r.iou_s8[t]);
      std::printf("\n");
    }
    return 0;
  }
  if (*fit) {
    if (!learn::parse_head(f_head, &fo.head)) {
      std::fprintf(stderr, "hbeo-train: --head must be mdn or regression\n");
      return 2;
    }
    fo.channels.clear();
    for (size_t p = 0; p < f_channels.size();) {
      const size_t q = f_channels.find(',', p);
      fo.channels.push_back(std::stoi(f_channels.substr(p, q - p)));
      p = q == std::string::npos ? f_channels.size() : q + 1;
    }
    data::Dataset ds;
    learn::Subspace s;
    if (!load_dataset(f_dataset, &ds)) return 1;
    if (!f_classes.empty() && !data::select_classes(&ds, learn::fit_state::split_str(f_classes), &err)) {
      std::fprintf(stderr, "hbeo-train: --classes: %s\n", err.c_str());
      return 2;
    }
    if (!learn::load_subspace(f_sub, &s, &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::filesystem::create_directories(f_out);
    fo.command = command;
    fo.dataset_checksum = dataset_checksum(f_dataset);
    learn::FitResult res;
    if (!learn::fit(ds, s, fo, f_out, &res, &err) ||
        !learn::export_run(f_out, s, f_out + "/model.hbw", &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::printf("fit: %d epochs, %.0f s, %.1f img/s (%.1f per CPU-s), %s/model.hbw%s\n", res.epochs_done,
                res.wall_s, res.img_per_s, res.img_per_cpu_s, f_out.c_str(), res.stopped_by_budget ? " (budget)" : "");
    return 0;
  }
  if (*val) {
    data::Dataset ds;
    learn::Subspace s;
    if (!load_dataset(v_dataset, &ds)) return 1;
    std::map<std::string, std::string> st;
    if (!learn::fit_state::read_state(v_run + "/state.txt", &st)) {
      std::fprintf(stderr, "hbeo-train: %s/state.txt: cannot read\n", v_run.c_str());
      return 1;
    }
    // A run of some of the dataset's classes (fit --classes) sees only those.
    if (st["classes"] != learn::fit_state::join_strs(ds.classes) &&
        !data::select_classes(&ds, learn::fit_state::split_str(st["classes"]), &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::vector<learn::ValidationRow> rows;
    if (!learn::load_subspace(v_sub, &s, &err) || !learn::validate_run(v_run, ds, s, v_views, &rows, &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::printf("%-10s %-11s %6s %6s %6s %8s %8s %6s\n", "class", "kind", "views", "acc", "IoU", "pose", "median",
                ">15");
    for (const auto& r : rows)
      std::printf("%-10s %-11s %6zu %6.3f %6.3f %8.2f %8.2f %5.1f%%\n", r.cls.c_str(), r.kind.c_str(), r.views,
                  r.s.val_acc, r.s.val_iou, r.s.val_mean_deg, r.s.val_median_deg, 100 * r.s.val_gross);
    return 0;
  }
  if (*exp) {
    learn::Subspace s;
    if (!learn::load_subspace(e_sub, &s, &err) || !learn::export_run(e_run, s, e_out, &err, e_threshold, learn::fit_state::split_str(e_pose))) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::printf("export: %s\n", e_out.c_str());
    return 0;
  }
  if (*imp) {
    data::Dataset ds;
    if (!load_dataset(i_dataset, &ds)) return 1;
    learn::HbwFile f;
    if (!codegen::read_weights(i_hbw, &f, &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    // The parent's own provenance travels in the command (export's train.init_command).
    io.command = command;
    for (const char* k : {"train.dataset_checksum", "train.command"})
      if (const std::string* v = f.get(k)) io.command += std::string(" | parent ") + k + "=" + *v;
    io.dataset_checksum = dataset_checksum(i_dataset);
    learn::ImportReport rep;
    if (!learn::import_hbw(f, ds, io, i_out, &rep, &err)) {
      std::fprintf(stderr, "hbeo-train: %s\n", err.c_str());
      return 1;
    }
    std::printf("import: %s -> %s (subspace %s/subspace.hbs); BatchNorm from %d training views; "
                "max |output - file's| %.3g eval mode, %.3g training mode (outputs up to %.3g)\n",
                i_hbw.c_str(), i_out.c_str(), i_out.c_str(), rep.calib_views, rep.max_abs_diff_eval,
                rep.max_abs_diff_train, rep.max_abs_output);
    return 0;
  }
  return 0;
}
