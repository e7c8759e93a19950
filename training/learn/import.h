// A committed .hbw file turned back into a run directory of the trainer
// (fit.h), so that `hbeo-train fit --init-from` can fine-tune a deployed
// model without the run it came from. Host only.
//
// Export folds each BatchNorm into its conv (hbw.h), which loses the split
// between the conv and the normalisation. The import puts it back from data:
// the conv keeps the folded weights, and each BatchNorm is set from the
// per-channel mean m and variance v of its conv's output over calibration
// views (gamma = sqrt(v + eps), beta = b + m, running statistics m and v).
// In eval mode that is the file's network again (to float rounding); in
// training mode a batch whose statistics match the calibration's gives the
// same output, so a fine-tune starts where the file's network stands.
// The head's shape rows are restandardised over the dataset's training
// objects (fit_epoch.h shape_targets), as a fit of that dataset would have
// them; the subspace is the file's own (its int8 basis, dequantised).
#pragma once
#include <string>

#include "data/dataset.h"
#include "hbw.h"
#include "subspace.h"

namespace hbeo::learn {

struct ImportOptions {
  int calib_views = 2048;  // training views, evenly strided, for the BatchNorm statistics
  std::string command;     // provenance, as fit's
  std::string dataset_checksum;
};

struct ImportReport {
  int calib_views = 0;
  // Largest |difference| of the head outputs (basis units for the shape
  // rows) between the imported network in eval mode and the file's, over
  // the calibration views.
  double max_abs_diff_eval = 0;
  // The same in training mode (each batch's own statistics), for one batch.
  double max_abs_diff_train = 0;
  double max_abs_output = 0;  // largest |output| of the file's network there
};

// The file's subspace: dequantised basis plus the file's int8 basis and scales.
bool subspace_from_hbw(const HbwFile& f, Subspace* sub, std::string* error);

// Writes dir/state.txt, dir/checkpoint.pt, dir/optimizer.pt (a fresh Adam's)
// and dir/subspace.hbs. Refuses a file whose network, classes, crop or grid
// differ from what a fit of ds would train.
bool import_hbw(const HbwFile& f, const data::Dataset& ds, const ImportOptions& opt, const std::string& dir,
                ImportReport* report, std::string* error);

}  // namespace hbeo::learn
