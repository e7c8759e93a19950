// One whole evaluation: objects x views x tracks through the estimator, then
// the JSON, the figures and the RESULTS.md section. Shared by hbeo-eval and
// the end-to-end test.
#pragma once
#include <string>
#include <vector>

#include "evaluate.h"
#include "report.h"

namespace hbeo::eval {

struct RunConfig {
  EvalOptions options;
  const ModelDesc* mdn = nullptr;
  const ModelDesc* regression = nullptr;  // may be null
  std::string out_dir;                    // eval.json, curve data, gnuplot scripts
  std::string results_md;                 // empty: no markdown
  std::string fig_dir;                    // PNGs; empty: out_dir/figures
  std::string fig_rel;                    // how the markdown links to fig_dir (relative to results_md)
  bool plots = true;                      // run gnuplot
  int threads = 1;                        // workers, one object each at a time (results do not depend on it)
  RunInfo info;
};

// Returns false with a message on the first hard error (a view that fails is
// a record, not an error).
bool run_evaluation(RunConfig cfg, const std::vector<EvalObject>& objects, std::string* error);

}  // namespace hbeo::eval
