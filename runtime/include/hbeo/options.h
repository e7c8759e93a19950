// hbeo::Options — what one estimator does: its mode, backend, the proposal
// that draws each step's pose and the verifier terms that score it.
//
// The estimator composes its parts from these fields once, at init
// (docs/runtime.md, "Structure"): the fields choose units, they are not read
// again in the anytime loop. The defaults (Options()) are the most accurate
// configuration measured on the validation split (docs/runtime.md, "Choosing
// a configuration"; their cost against the paper's is in docs/RESULTS.md):
// the posterior with test-time mirroring, the depth residual, pinhole views
// rectified to orthographic crops, shape-completion re-ranking of the top k
// and a refinement of the MAP against its completed shape. Presets:
//   Options::paper()        the paper's HBEO-MDN Posterior (eq. 10), as published
//   Options::recommended()  the defaults, by name
#pragma once
#include <cstdint>

namespace hbeo {

constexpr int kMaxTopK = 16;
constexpr int kMaxRetrievalCandidates = 16;
constexpr int kMaxWorkers = 8;
constexpr int kMaxRefineSteps = 256;

// A caller's parallel-for, the way XNNPACK takes a pthreadpool: the runtime
// starts no thread of its own. It must call task(task_ctx, i, worker) exactly
// once for every i in [0, n), with worker in [0, Options::workers) and no two
// calls with the same worker at the same time, and return when all are done.
// A serial loop (worker 0 for every i) is a valid implementation.
using ParallelTask = void (*)(void* task_ctx, int index, int worker);
using ParallelFor = void (*)(void* ctx, int n, ParallelTask task, void* task_ctx);

enum class Mode : uint8_t {
  kPosterior = 0,      // paper eq. 10 (MAP): ln p(r) - ln(e_R^4 + eps)
  kLikelihood = 1,     // paper eq. 9 (MLE) only: no raycast
  kPointEstimate = 2,  // one step: regression output, or the top mdn mean
  kUniformSdf = 3,     // baseline: uniform SO(3) samples scored by e_R alone
};

enum class Backend : uint8_t { kReference = 0, kXnnpack = 1 };

struct Options {
  Mode mode = Mode::kPosterior;
  Backend backend = Backend::kReference;
  int top_k = 8;  // candidates kept, 1..kMaxTopK
  // Mode-separated top k (docs/runtime.md, "Options"): a sampled candidate
  // within this angle of a better-scored one in the top k does not enter it,
  // and one that enters drops the worse ones within the angle, so the k kept
  // poses are pairwise at least this far apart and the later phases (shape
  // retrieval, completion) re-score distinct modes, not one mode's
  // neighbours (alternative hypotheses for a caller). The MAP is the same
  // sample either way. 0 keeps the k best scores; [0, 180] degrees. Off in
  // both presets: 30 degrees lost on val with the shape retrieval.
  float top_k_separation_deg = 0.0f;
  // An object the network classifies as a class the model gives no pose for
  // (ModelDesc::no_pose_classes, e.g. the default model's table and bed,
  // whose poses measured unusable: docs/RESULTS.md) ends begin() with
  // Status::kPoseUnsupported: Result holds the class probabilities and shape
  // coefficients, no pose, and no step runs. Off: every class gets a pose
  // (for evaluating those classes).
  bool pose_classes_only = true;

  // --- proposal (runtime/src/proposal.cpp) ---
  // The first K steps are the mixture's component means, highest weight first.
  bool means_first = false;
  // Test-time mirroring (posterior, likelihood and point-estimate modes, mdn
  // head; init drops it otherwise): a second network pass on the column-mirrored crop, which sees the
  // object mirrored across its lateral plane at pose F R M. The pose density
  // is the equal mix of both passes' mixtures (the mirrored one read through
  // r -> log(F exp(r) M), with that map's Jacobian); odd steps sample the
  // mirrored mixture. The decoded occupancy and class probabilities are the
  // mean of the two passes; Result::shape stays the plain pass's
  // coefficients. The point estimate is the component mean, of both passes'
  // 2K, where the mixed density is highest (docs/runtime.md).
  bool mirror_tta = true;

  // Exact pruning: a candidate that cannot enter the top k whatever its render
  // is not rendered (Candidate::scored false, Result::steps_pruned). The top
  // k, MAP and MLE are the same bits either way; off renders every candidate
  // (its e_R for a caller that wants them all).
  bool prune = true;

  // --- verifier terms (runtime/src/verifier.cpp) ---
  // Silhouette prior, paper eq. 8: ln prior = -sdf_weight ln(e_R^4 + prior_eps).
  // sdf_weight 1 is the paper's eq. 10; 0 leaves the mixture alone.
  float prior_eps = 1.0f;
  float sdf_weight = 1.0f;
  // Depth residual: -w * (mean clipped absolute depth difference, median
  // aligned, crop widths) where both silhouettes cover (docs/runtime.md).
  bool depth_residual = true;
  float depth_residual_weight = 300.0f;
  float depth_residual_clip = 0.1f;  // crop widths
  // Pinhole views only (ignored for orthographic ones): render each candidate
  // through the crop's virtual pinhole camera, at the distance the input's
  // depth gives, instead of orthographically, against the adapter's own
  // (keystoned) crop. Off: the paper's orthographic silhouette. The defaults
  // rectify instead, which measured better on the validation split.
  bool perspective = false;
  // Pinhole views only (ignored for orthographic ones): the network reads the
  // view rectified to the crop an orthographic camera looking along the crop
  // centre's ray would give (kernels::rectify_view: each object pixel
  // back-projected with its metric depth and splatted), instead of the
  // keystoned pinhole crop; the orthographic verifier, the depth residual and
  // the completion compare candidates against that crop too. With
  // `perspective` as well, the silhouette and depth terms keep the pinhole
  // crop and the completion still reads the rectified one (its orthographic
  // back-projection does not model the keystone).
  bool rectify = true;

  // --- shape completion re-ranking (runtime/src/verifier.cpp, docs/runtime.md
  // "Shape completion") ---
  // After the last step of the budget, each of the top k candidates is
  // re-rendered, the crop's depth back-projected into the canonical grid at
  // its pose (occupied / free / unknown voxels), and the shape coefficients
  // solved over the known voxels, regularised toward the network's
  // (completion_lambda); the fit residual (Candidate::completion) re-ranks
  // the top k: with completion_weight 0 by the residual alone, otherwise
  // ln posterior -= completion_weight * residual. Runs only in the modes that
  // render (posterior, uniform) with a model whose shape dimension is at most
  // 64 and whose grid is even; otherwise init drops it (every
  // Candidate::completion stays -1). It is a phase of the anytime loop: one
  // step() per top candidate after the budget's sampling steps; a deadline
  // before or inside it leaves the posterior's order (Result::completion_steps).
  bool completion = true;
  float completion_lambda = 0.1f;  // val: 0.1 best of 0.03 .. 1 (docs/runtime.md)
  float completion_weight = 0.0f;

  // --- local refinement (runtime/src/refine.cpp, docs/runtime.md
  // "Refinement") ---
  // After the sampling steps (and the completion phase), refine_steps steps
  // of a compass search around the MAP: each rotates it by +-delta about one
  // crop-frame axis, renders and scores that pose, and keeps it if its ln
  // posterior is higher; six misses in a row halve delta (first
  // refine_step_deg). The MAP may then be a pose no sample drew
  // (Candidate::step >= the budget); the MLE stays the best-density sample.
  // Posterior and uniform modes (init drops it in the others); 0 is off.
  int refine_steps = 24;         // 0..kMaxRefineSteps (val with the retrieval: 24 of 8, 20, 24)
  float refine_step_deg = 2.0f;  // (0, 45]
  // With the completion phase: the refinement raycasts the MAP's completed
  // shape (its coefficients solved from the observation, decoded) instead of
  // the network's, the MAP re-scored with it first.
  bool refine_completed = true;

  // --- shape retrieval (hbeo/shape_library.h, docs/runtime.md "Shape
  // retrieval") ---
  // With a shape library (the model's, ModelDesc::library, or the caller's,
  // Estimator::set_shape_library) and no known shape: begin() ranks the
  // library's exemplars of the predicted class by their voxels' IoU with the
  // decoded shape, and after the budget's sampling steps a selection phase
  // renders the top k candidates with each of the first
  // retrieval_candidates of them (one step() per exemplar); the exemplar
  // with the highest ln posterior of any candidate becomes the verifier's
  // shape, the top k re-sorted by the scores it gave them, and the frame goes on
  // as one with a known shape (no completion phase; the refinement moves
  // against the exemplar). Without a library nothing changes. 0 is off.
  int retrieval_candidates = 3;  // 0..kMaxRetrievalCandidates (val: 3 of 2, 3, 5, 8)

  // --- parallel steps (Estimator::run; docs/runtime.md "Parallel steps") ---
  // run() renders and scores `workers` candidates at a time through
  // parallel_for (each worker with its own scratch: the arena must hold
  // arena_bytes(model, backend, workers)) and merges them in step order, so
  // the result bits are the same for every worker count. step() stays serial.
  int workers = 1;  // 1..kMaxWorkers; > 1 needs parallel_for
  ParallelFor parallel_for = nullptr;
  void* parallel_ctx = nullptr;

  // The paper's configuration: Posterior (eq. 10) with the orthographic
  // silhouette prior alone, one network pass, no re-ranking.
  static Options paper() {
    Options o;
    o.mirror_tta = false;
    o.depth_residual = false;
    o.perspective = false;
    o.completion = false;
    o.rectify = false;
    o.refine_steps = 0;
    o.refine_completed = false;
    o.retrieval_candidates = 0;
    o.top_k_separation_deg = 0.0f;
    return o;
  }
  // The defaults (docs/RESULTS.md, the rows marked "default").
  static Options recommended() { return Options{}; }
};

}  // namespace hbeo
