// One training epoch of the trainer (fit.h): the epoch's order and learning
// rate, its batches (inputs, labels, mirroring) and optimiser steps on the
// loss of paper eq. 6. Internal to the trainer.
#pragma once
#include <chrono>
#include <cstdint>
#include <vector>

#include "fit.h"

namespace hbeo::learn::fit_epoch {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Input batch from the dataset's stored crops (dataset.h decode_depth),
// views[b0..b1); samples with flip[i - b0] set are mirrored (mirror.h).
torch::Tensor make_input(const data::Dataset& ds, const std::vector<int>& views, size_t b0, size_t b1,
                         const std::vector<char>* flip = nullptr);

// Shape targets o' = W^T o (eq. 1), standardised over the training objects.
struct ShapeTargets {
  torch::Tensor rows;       // one per object; rows nobj..2 nobj-1: the objects mirrored in z (mirror.h), when used
  torch::Tensor mean, std;  // over the training objects' rows
};
// The targets of every object of ds in the subspace (mirrored rows when opt.mirror > 0).
ShapeTargets shape_targets(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt);

// What the epochs train with: fixed over a run.
struct Trainer {
  const data::Dataset& ds;
  const FitOptions& opt;
  const NetConfig& cfg;
  HbeoNet& net;
  torch::optim::Adam& adam;
  const ShapeTargets& targets;
  torch::Tensor shape_w;  // per-coefficient weights of the shape term (FitOptions::shape_loss)
};

// Running sums of the batch losses over an epoch.
struct EpochSums {
  double loss = 0, pose = 0, shape = 0, cls = 0;
  long batches = 0;
};

// The epoch's views: the pool shuffled by (seed, epoch) only, so a resumed
// run sees the same batches, cut to per_epoch.
std::vector<int> epoch_order(const std::vector<int>& pool, uint64_t seed, int epoch, size_t per_epoch);

// Linear schedule (--lr-final); depends on the epoch only (resume-safe).
void set_epoch_lr(const FitOptions& opt, int epoch, torch::optim::Adam& adam);

// One epoch's training pass over order (started at t0), progress lines every 10 s when verbose.
EpochSums train_epoch(Trainer& tr, const std::vector<int>& order, int epoch, Clock::time_point t0);

}  // namespace hbeo::learn::fit_epoch
