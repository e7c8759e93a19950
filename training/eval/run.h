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

// The objects hbeo-eval evaluates: as load_test_objects (evaluate.h; both
// load each row with load_object), with the manifest's classes checked when
// classes is given (against classes and the standard ones,
// data::resolve_classes: an unknown class is an error naming the row, another
// case is read as the known spelling with a note), and one line per object
// with its metric size (data::size_report), with a warning where that is
// implausible for its class. Rows of the split whose class is not evaluated
// are counted in a note.
struct LoadedObjects {
  std::vector<EvalObject> objects;
  std::vector<std::string> skipped, notes, sizes, warnings;
};
bool load_eval_objects(const std::string& manifest, const std::string& cache, data::Split split,
                       const std::vector<std::string>& classes, LoadedObjects* out, std::string* error);

// Returns false with a message on the first hard error (a view that fails is
// a record, not an error).
bool run_evaluation(RunConfig cfg, const std::vector<EvalObject>& objects, std::string* error);

}  // namespace hbeo::eval
