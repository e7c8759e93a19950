// hbeo-eval's outputs: the JSON file (every per-view record and the
// aggregates), the figures (gnuplot for the error-against-N curves, PNG tiles
// for the SDF example) and the section of docs/RESULTS.md between the
// eval markers (anything outside them is kept).
#pragma once
#include <string>
#include <vector>

#include "evaluate.h"

namespace hbeo::eval {

struct RunInfo {
  std::string command;          // the exact command line
  std::string wrapper;          // the script that ran it (HBEO_EVAL_WRAPPER), or empty
  std::string model, baseline;  // paths as given
  unsigned model_crc = 0, baseline_crc = 0;
  std::string model_note, baseline_note;  // training provenance of each model
  EvalOptions options;
  std::vector<std::string> skipped;  // objects that failed to load
  int objects = 0;
  int threads = 1;  // worker threads of the run (one estimate runs on one thread)
  double wall_s = 0;
};

bool write_json(const std::string& path, const RunInfo& info, const std::vector<ViewRecord>& recs,
                const std::vector<TrackAggregate>& aggs, std::string* error);
// Every row of every track, one entry per class ("all" for the whole track):
// method, key, N, track, class -> views, mean, gross share, runtime. The row
// of the estimator's default options has "(default)" in its method and
// default = true. Written beside the RESULTS file (docs/results/summary.json).
bool write_summary_json(const std::string& path, const std::vector<TrackAggregate>& aggs,
                        std::string* error);
std::string default_row_key();

// Figure 3 per track: <fig_dir>/error_vs_n_<track>.png (data and script in
// data_dir). False with a message if gnuplot is missing or fails.
bool plot_error_vs_n(const TrackAggregate& a, int steps, const std::string& data_dir,
                     const std::string& fig_dir, std::string* png, std::string* error);
// Figure 2: input / good / poor candidate, depth over SDF, as one PNG.
bool write_sdf_figure(const FigureExample& f, const std::string& path, std::string* error);

// The markdown between <!-- eval:begin --> and <!-- eval:end -->.
std::string results_markdown(const RunInfo& info, const std::vector<TrackAggregate>& aggs,
                             const std::vector<std::string>& figures_rel,
                             const FigureExample& fig, const std::string& fig2_rel);
// Replaces the marked section of path (appends it if absent; creates the file).
bool merge_results(const std::string& path, const std::string& section, std::string* error);

}  // namespace hbeo::eval
