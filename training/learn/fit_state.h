// The run directory of the trainer (fit.h): state.txt, key=value lines with
// the run's network, options, provenance and per-epoch figures (what resume,
// warm start and export read back), and the checkpoint (checkpoint.pt:
// weights and target standardisation; optimizer.pt: Adam's state). Internal
// to the trainer.
#pragma once
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fit.h"

namespace hbeo::learn::fit_state {

using State = std::vector<std::pair<std::string, std::string>>;

// Written to a temp file and renamed, so a crash leaves the last state whole.
bool write_state(const std::string& path, const State& st);
bool read_state(const std::string& path, std::map<std::string, std::string>* st);

std::string fmt(double v);  // 17 significant digits: doubles round-trip
std::string join_ints(const std::vector<int>& v);
std::vector<int> split_ints(const std::string& s);
std::string join_strs(const std::vector<std::string>& v);
std::vector<std::string> split_str(const std::string& s);

// Loss weights, shape term, learning rate schedule and warm start of a run, in one
// line of state.txt (a resumed run must match it).
std::string schedule_string(const FitOptions& o);

// What a warm-started run records of the run it started from (state.txt).
struct InitFrom {
  std::string epochs, wall_s, command;
};

// The state after epochs_done epochs: network, options, provenance, history.
State run_state(const data::Dataset& ds, const FitOptions& opt, const NetConfig& cfg, const InitFrom& init,
                const std::vector<EpochStats>& history, int epochs_done, double wall_s);
// The first `epochs` epochs' figures of a state (the ones run_state writes).
std::vector<EpochStats> read_history(std::map<std::string, std::string>& st, int epochs);

void save_checkpoint(const std::string& dir, HbeoNet& net, torch::optim::Adam& adam,
                     const torch::Tensor& tmean, const torch::Tensor& tstd);
void load_model(const std::string& dir, HbeoNet& net, torch::Tensor* tmean, torch::Tensor* tstd);
void load_optimizer(const std::string& dir, torch::optim::Adam& adam);

std::vector<float> to_vec(const torch::Tensor& t);

}  // namespace hbeo::learn::fit_state
