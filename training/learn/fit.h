// The trainer: Adam on lambda_p pose + lambda_s shape + lambda_c class
// (paper eq. 6; all lambda = 1 by default), checkpoints each epoch, bit-exact
// resume, a wall-clock budget, validation each epoch, optional warm start from
// another run and a linear learning-rate schedule. Host only.
#pragma once
#include <string>
#include <vector>

#include "data/dataset.h"
#include "hbw.h"
#include "net.h"
#include "subspace.h"

namespace hbeo::learn {

struct FitOptions {
  Head head = Head::kMdn;
  int epochs = 20;
  int batch = 64;
  int threads = 1;
  uint64_t seed = 1;
  double minutes = 0;        // 0: no budget
  int views_per_epoch = 0;   // 0: all training views
  int val_views = 2000;      // cap, evenly strided over the held-out views
  double lr = 1e-3;
  double lr_final = -1;      // < 0: constant lr; else linear from lr (epoch 1) to lr_final (last)
  double lambda_p = 1, lambda_s = 1, lambda_c = 1;
  // Shape term over the standardised coefficients z = (o' - mean) / std:
  //  "standardised": mean_j (dz_j)^2 — every coefficient alike;
  //  "voxel": mean_j w_j (dz_j)^2, w_j = std_j^2 / mean(std^2) — the squared
  //   voxel-space error of the decoded shape (orthonormal basis), so the
  //   coefficients that carry most of the shape count most.
  std::string shape_loss = "standardised";
  // Share of training samples seen mirrored (mirror.h): columns reversed,
  // pose F R M, shape target the object mirrored in z. Drawn per sample from
  // (seed, epoch, position), so a resumed run sees the same ones.
  double mirror = 0;
  // Each real (not procedural) training view enters the epoch's pool this
  // many times, so the real objects weigh more than their share of views.
  int real_weight = 1;
  std::string init_from;     // run directory whose weights start this run (fresh optimiser)
  std::vector<int> channels{16, 32, 64, 128, 64};
  int fc = 256;
  bool resume = false;
  bool verbose = true;
  std::string command;        // provenance
  std::string dataset_checksum;
};

struct EpochStats {
  int epoch = 0;
  double loss = 0, pose = 0, shape = 0, cls = 0;  // training means
  double val_acc = 0, val_iou = 0;
  double val_mean_deg = 0, val_median_deg = 0, val_gross = 0;  // > 15 deg rate
  double real_mean_deg = -1, real_gross = -1;  // the same on the real val views only (-1: none)
  double img_per_s = 0, seconds = 0;
  double img_per_cpu_s = 0;  // per second of process CPU time: robust to a shared machine
};

struct FitResult {
  std::vector<EpochStats> history;
  int epochs_done = 0;
  bool stopped_by_budget = false;
  double wall_s = 0;  // over all resumed runs
  double img_per_s = 0;
  double img_per_cpu_s = 0;
};

// Trains into out_dir (checkpoint.pt, optimizer.pt, state.txt, model.hbw).
// Returns false with *error on bad input.
bool fit(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt,
         const std::string& out_dir, FitResult* result, std::string* error);

// Writes the .hbw of the checkpoint in run_dir; pose_classes: its metadata
// `pose_classes` (empty: every class gets a pose).
bool export_run(const std::string& run_dir, const Subspace& sub, const std::string& out_path,
                std::string* error, float shape_threshold = 0.5f,
                const std::vector<std::string>& pose_classes = {});

// Validation of a network on a set of views (eval mode).
EpochStats evaluate(HbeoNet& net, const data::Dataset& ds, const Subspace& sub,
                    const std::vector<int>& views, const std::vector<float>& tmean,
                    const std::vector<float>& tstd);

// The network of a run directory's checkpoint on the dataset's val views
// (its test views when it has no val split), per class and kind (real
// meshes, procedural shapes; stretched copies count as real), and over all
// (class "all"): class accuracy, shape IoU of the decoded prediction, pose
// error of the top component's mean. At most max_views views per class and
// kind, evenly strided. The dataset's classes must be the run's (select them
// first: data::select_classes). hbeo-train validate prints it.
struct ValidationRow {
  std::string cls, kind;  // kind: "real", "procedural", "all"
  size_t views = 0;
  EpochStats s;
};
bool validate_run(const std::string& run_dir, const data::Dataset& ds, const Subspace& sub, int max_views,
                  std::vector<ValidationRow>* rows, std::string* error);

}  // namespace hbeo::learn
