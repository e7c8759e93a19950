// hbeo::Estimator — allocation-free anytime orientation estimator (HBEO-MDN).
//
//   alignas(64) static uint8_t arena[hbeo::models::default_::kArenaBytes];
//   hbeo::Estimator est;
//   est.init(arena, sizeof arena, &hbeo::models::default_::kModel);
//   hbeo::Result r;
//   est.estimate(view, hbeo::Budget{100}, /*seed=*/1, &r);
//
// init() lays out every buffer in the caller's arena; after it, no call makes
// a heap allocation, throws, or reads a clock (a deadline uses the caller's
// clock function). Same model + view + seed + step budget => the same result
// bits on every build (DESIGN.md, determinism).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"
#include "hbeo/model.h"
#include "hbeo/options.h"
#include "hbeo/pipeline.h"
#include "hbeo/renderer.h"
#include "hbeo/shape_library.h"

namespace hbeo {

// Deadline clock: nanoseconds from any fixed origin, supplied by the caller.
using ClockFn = uint64_t (*)(void* ctx);

struct Budget {
  int steps = 100;             // >= 1; the deterministic budget
  ClockFn clock = nullptr;     // optional deadline
  void* clock_ctx = nullptr;
  uint64_t deadline_ns = 0;    // absolute, in the clock's units
};

// One input: a segmented depth image and its camera.
struct View {
  kernels::DepthImage image;
  kernels::Camera camera;
};

struct Pose {
  float r[3];  // axis-angle, |r| <= pi, real camera frame
  float R[9];  // row-major, p_cam = R p_obj
};

struct Result {
  Status status = Status::kNotReady;  // kOk, or kDeadline (result still valid)
  int steps_done = 0;
  int steps_pruned = 0;        // steps whose candidate was not rendered (exact pruning)
  // Completion-phase steps done (Options::completion, not in steps_done):
  // the top k has been re-ranked when this equals n_top after the budget
  // (0 for a frame begun with a known shape, which has no such phase).
  int completion_steps = 0;
  // Refinement steps done (Options::refine_steps, not in steps_done).
  int refine_steps = 0;
  // Shape-retrieval steps done (Options::retrieval_candidates, one per
  // exemplar tried; not in steps_done).
  int retrieval_steps = 0;
  int budget = 0;
  Pose map;                    // highest ln posterior so far
  Pose mle;                    // highest ln p(r) so far
  int n_classes = 0;
  int class_id = -1;
  float class_prob[kMaxClasses];
  int shape_dim = 0;
  const float* shape = nullptr;  // shape coefficients o' (in the arena)
  int n_top = 0;
  Candidate top[kMaxTopK];       // best first by log_post; ties: earlier step
  Candidate mle_candidate;
  float ray_R[9];                // crop frame -> real camera (adapter.h)
  // Shape retrieval (Options::retrieval_candidates): the library exemplar
  // the verifier raycasts from the end of the selection phase on, and its
  // voxels' IoU with the decoded shape; -1 (and 0) when none.
  int exemplar = -1;
  float exemplar_iou = 0.0f;
};

// 64-bit FNV-1a over every meaningful bit of a result (status, poses, class
// probabilities, shape coefficients, candidates): the golden tests' hash.
uint64_t result_hash(const Result& r, uint64_t h = 0xcbf29ce484222325ull);

// The arena plan: every buffer the estimator uses, with its lifetime in the
// phases of one estimate. Buffers whose lifetimes do not overlap share bytes
// (a greedy first-fit planner over lifetimes, largest buffer first, as
// tflite-micro's greedy planner); docs/runtime.md shows the default model's
// plan. Offsets are from the 64-aligned arena start.
enum Phase : uint8_t {
  kPhaseAdapt = 0,     // input adapter -> crop depth and mask
  kPhaseLayer0 = 1,    // network layer i runs in phase kPhaseLayer0 + i
  // then, after the last layer (phase_decode(model) etc.):
  //   decode  shape decode and the verifier's grid
  //   input   input SDF, candidate list reset
  //   steps   the anytime steps (and the completion phase)
  //   refine  the refinement's moves (Options::refine_steps)
};

enum ArenaBuf : uint8_t {
  kBufCropDepth = 0,   // network input: the adapted crop's depth
  kBufCropMask,        // the crop's mask (u8)
  kBufHead,            // head outputs of the plain pass (Result::shape points here)
  kBufHeadMirror,      // head outputs of the mirrored pass (Options::mirror_tta)
  kBufOccupancy,       // decoded occupancy, grid^3 floats
  kBufOccupancyMirror, // the mirrored pass's occupancy (Options::mirror_tta)
  kBufGrid,            // kernels::VoxelGrid the verifier raycasts
  kBufInputSdf,        // SDF of the crop mask
  kBufSdfScratch,      // sdf_f32_u8 scratch (input SDF, then each candidate's)
  kBufTop,             // kMaxTopK candidates
  kBufSilhouette,      // candidate silhouette (u8)
  kBufCandDepth,       // candidate depth (perspective render, depth residual)
  kBufCandSdf,         // candidate SDF
  kBufResidual,        // depth residual: per-pixel differences
  kBufResidualSort,    // depth residual: the copy the median is selected in
  kBufViewDepth,       // Options::rectify: the adapter's own crop of a pinhole view (depth)
  kBufViewMask,        // Options::rectify: its mask (u8)
  kBufCompleteGram,    // shape completion: the model's coarse Gram (kernels::CompleteGram, at init)
  kBufCompleteGramScratch,  // shape completion: the Gram's double sums while init builds it
  kBufCompleteLabels,  // shape completion: occupied / free counts per coarse block
  kBufCompleteClasses, // shape completion: the crop's pixel classes (u8)
  kBufCompleteSolve,   // shape completion: the solve's matrices
  kBufCompleteCoeff,   // shape completion: each top candidate's completed coefficients
  kBufCompletedOccupancy,  // refinement: the MAP's completed shape, decoded (Options::refine_completed)
  kBufWorkers,         // step scratch of workers 1 .. workers - 1 (Options::workers)
  kBufBackend,         // XNNPACK operators and buffers (Backend::kXnnpack)
  kBufLayer0,          // output of network layer i (the last layer writes kBufHead)
  kArenaBufs = kBufLayer0 + kMaxLayers - 1
};

struct ArenaBuffer {
  const char* name = nullptr;  // null: not used by this model and options
  std::size_t offset = 0, bytes = 0;
  int first = 0, last = 0;     // phases, inclusive
};

struct ArenaPlan {
  ArenaBuffer buf[kArenaBufs];
  int phase_decode = 0, phase_input = 0, phase_steps = 0, phase_refine = 0;
  int workers = 1;
  std::size_t worker_bytes = 0;  // one extra worker's share of kBufWorkers
  std::size_t total = 0;  // bytes from the arena start to the end of the last buffer
  std::size_t offset(ArenaBuf b) const { return buf[b].offset; }
  std::size_t bytes(ArenaBuf b) const { return buf[b].bytes; }
};

// Plans the arena for a model: every buffer that any Options of this backend
// and worker count may use (so one arena size serves every option).
// codegen's kArenaBytes is plan.total for Backend::kReference and one worker.
// kBadModel for an invalid model, kInvalidArgument for workers outside
// 1..kMaxWorkers.
Status plan_arena(const ModelDesc& model, Backend backend, ArenaPlan* plan, int workers = 1);
std::size_t arena_bytes(const ModelDesc& model, Backend backend = Backend::kReference, int workers = 1);

// What the last begin() computed, read-only: the network's input and outputs,
// the pose density and the verifier's shape and camera. For tools that draw an
// answer (renderer.h) and for tests; valid until the next begin().
struct FrameState {
  // The crop the verifier compares against, input x input: the network's
  // input, or with Options::rectify and the perspective verifier on a pinhole
  // view the adapter's own crop (the network reads the rectified one).
  const float* crop_depth = nullptr;
  const uint8_t* crop_mask = nullptr;
  // The crop the shape completion back-projects, input x input: always the
  // network's input (with Options::rectify on a pinhole view the rectified
  // crop, whose geometry is orthographic like the completion's own render),
  // also when the perspective verifier compares against the adapter's crop.
  const float* net_depth = nullptr;
  const uint8_t* net_mask = nullptr;
  const float* crop_sdf = nullptr;     // SDF of crop_mask (null in likelihood mode)
  const float* head = nullptr;         // head outputs (docs/weights-format.md)
  const float* head_mirror = nullptr;  // the mirrored pass's (Options::mirror_tta), or null
  // pass[0]: the plain pass's mixture (crop frame); pass[1] the mirrored
  // pass's (mirrored crop's frame), with Options::mirror_tta.
  PoseDensity density{};
  kernels::AdapterInfo adapter{};
  kernels::RectifyInfo rectify{};      // Options::rectify on a pinhole view, else zeros
  // What the verifier raycasts, or null: the decoded (or known) shape; with
  // Options::refine_completed, from the end of the completion phase on, the
  // MAP's completed shape; with a shape library, during the selection phase
  // the exemplar being tried and after it the one picked (Result::exemplar).
  const kernels::VoxelGrid* shape = nullptr;
  CropCamera camera{};                 // how the verifier renders candidates
};

class Estimator {
 public:
  Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;
  ~Estimator();

  // arena must be 64-byte aligned, at least arena_bytes(model) long, and
  // outlive the estimator (the destructor releases XNNPACK operators in it).
  // Composes the proposal and the verifier terms from options (options.h).
  // A choice that does not apply to the mode or the model (mirroring without
  // a mixture, completion in a mode that does not render or with a model it
  // cannot solve) is dropped: options() returns the options as they run.
  Status init(void* arena, std::size_t arena_size, const ModelDesc* model,
              const Options& options = Options());
  // Adapter, network, shape decode, mixture, input SDF; resets the candidates.
  // known_shape (optional): the object's own occupancy grid (the model's grid
  // size, canonical frame of kernels/raycast.h), for a caller that knows the
  // instance (a CAD model): the verifier raycasts it instead of the decoded
  // shape. Build it with kernels::voxel_grid_build_u8. It is copied; the
  // network's shape coefficients are still reported. With it neither the
  // shape retrieval (Options::retrieval_candidates) nor the completion
  // phase (Options::completion) runs: the shape needs no completing,
  // and re-ranking by the subspace's fit measured worse than the posterior's
  // order (docs/runtime.md, "Shape completion"); completion_steps stays 0.
  // A grid of another size or without an occupied voxel -> kInvalidArgument.
  // On failure result() holds no pose and its status is the failure's.
  Status begin(const View& view, uint64_t seed, int budget_steps,
               const kernels::VoxelGrid* known_shape = nullptr);
  // The caller's shape library (shape_library.h), in place of the model's
  // (ModelDesc::library; init() sets that one, or none): from the next
  // begin() on, a frame without a known shape picks its exemplar
  // (Options::retrieval_candidates). Not copied: it must outlive its use.
  // Null: no library. One that does not fit the model -> kInvalidArgument,
  // and the earlier one stays. Needs init() first (kNotReady). A frame
  // already begun keeps the library it began with.
  Status set_shape_library(const ShapeLibrary* library);
  const ShapeLibrary* shape_library() const { return library_; }
  // One candidate: drawn by the proposal, scored by the verifier. drawn (may
  // be null) receives it, whether or not it entered the top k.
  // With Options::completion, the budget's sampling steps are followed by
  // the completion phase, one step per top candidate: it re-scores that
  // candidate (drawn receives it, Candidate::completion set; steps_done does
  // not count these) and the last one re-ranks the top k; until then result()
  // keeps the posterior's order. With a shape library the completion is
  // replaced by the selection phase (Options::retrieval_candidates), one
  // step per exemplar tried (drawn receives the best candidate with it;
  // Result::retrieval_steps counts them); the last one sets the exemplar
  // and re-ranks the top k. Then, with Options::refine_steps, the
  // refinement: one compass move of the MAP per step (drawn receives the
  // pose it tried, Candidate::step >= the budget; Result::refine_steps
  // counts them), the MAP replaced when the move scores higher.
  // kBudgetExhausted once all of them are done.
  Status step(Candidate* drawn = nullptr);
  // Steps until the budget of begin() is spent (and the completion and
  // refinement phases done) or the caller's clock reaches deadline_ns
  // (checked before every step, the first and the later phases' included; then
  // kDeadline, and result() holds the best so far, or kNoCandidate if no
  // step ran). kNoCandidate when the budget is spent and no candidate could
  // be scored: kOk always comes with a pose.
  Status run(ClockFn clock = nullptr, void* clock_ctx = nullptr,
             uint64_t deadline_ns = 0);
  // Best so far; after begin(). Its status says whether it holds a pose:
  // kOk or kDeadline do (finite, |r| <= pi, R a rotation), anything else not.
  const Result& result() const { return result_; }
  // begin + run, result copied to *out.
  Status estimate(const View& view, const Budget& budget, uint64_t seed,
                  Result* out);

  // Message of the last failure (static text, never null).
  const char* message() const { return message_; }
  const ModelDesc* model() const { return model_; }
  // The options as they run (init's, less what does not apply).
  const Options& options() const { return opt_; }
  const Proposal& proposal() const { return proposal_; }
  const Verifier& verifier() const { return verifier_; }
  const ArenaPlan& arena_plan() const { return plan_; }
  std::size_t arena_used() const { return plan_.total; }
  // Bytes the XNNPACK network really took of its (upper-bound) region.
  std::size_t backend_bytes_used() const { return backend_used_; }
  // What the last begin() computed (see FrameState).
  const FrameState& frame() const { return frame_; }

 private:
  Status fail(Status s, const char* why);
  Status fail_begin(Status s, const char* why);
  Status check_begin_args(const kernels::VoxelGrid* known_shape, int budget_steps);
  Status adapt(const View& view);
  Status run_network();
  Status run_passes();
  void classify(Result* r) const;
  Status check_pose_class();
  Status build_shape(const kernels::VoxelGrid* known_shape);
  void build_density();
  Status prepare_input_sdf();
  void reset_candidates(uint64_t seed, int budget_steps);
  // The buffers one worker renders and scores a candidate in.
  struct StepScratch {
    uint8_t* silhouette;
    float *depth, *sdf, *residual, *residual_sort;
    void* sdf_scratch;
    std::size_t sdf_scratch_bytes;
  };
  StepScratch step_scratch(int worker) const;
  void draw(int step, Candidate* c) const;
  float log_lik_at(const float r[3]) const;
  bool prunable(const Candidate& c) const;
  void score(Candidate* c, int worker);
  void commit(const Candidate& c);
  Status run_parallel(ClockFn clock, void* clock_ctx, uint64_t deadline_ns);
  static void score_task(void* job, int index, int worker);
  void insert_top(const Candidate& c);
  bool separate_top(const Candidate& c);
  void publish();
  bool completion_pending() const { return completing_ >= 0 && completing_ < n_top_; }
  bool select_pending() const { return selecting_ >= 0 && selecting_ < select_n_; }
  void begin_select();
  void select_next(Candidate* done);
  void finish_select();
  int class_probabilities(float* prob) const;
  int class_of_frame() const;
  void after_sampling();  // the phase that follows the budget's sampling steps
  CompletionInput completion_input();
  void begin_completion();
  void complete_next(Candidate* done);
  bool refine_pending() const { return refining_ && refine_state_.done < refine_.steps; }
  void begin_refine();
  void use_completed_shape();
  void refine_next(Candidate* done);
  template <class T>
  T* buf(ArenaBuf b) const {
    return reinterpret_cast<T*>(arena_ + plan_.offset(b));
  }

  const ModelDesc* model_ = nullptr;
  Options opt_;
  ArenaPlan plan_{};
  uint8_t* arena_ = nullptr;
  bool ready_ = false;   // init succeeded
  bool begun_ = false;   // begin succeeded
  const char* message_ = "not initialised";

  // Composed at init from the options (pipeline.h).
  Proposal proposal_{};
  Verifier verifier_{};
  Completion completion_{};
  Refinement refine_{};

  void* backend_ = nullptr;
  std::size_t backend_used_ = 0;

  FrameState frame_{};
  int order_[kernels::kGmmMaxComponents] = {};  // components by weight, descending
  float point_r_[3] = {0, 0, 0};                // regression head's pose
  uint64_t seed_ = 0;
  int budget_ = 0;
  int steps_ = 0;
  int pruned_ = 0;
  int n_top_ = 0;
  float separation_trace_ = 3.0f;  // 1 + 2 cos(Options::top_k_separation_deg)
  // Completion phase: the next of completion_order_ to re-score (-1: none).
  int completing_ = -1;
  bool known_ = false;  // this frame's shape is the caller's known one (no completion)
  // Shape retrieval: the library in use, this frame's exemplars to try (by
  // IoU) and the selection phase's state.
  const ShapeLibrary* library_ = nullptr;
  const ShapeLibrary* select_lib_ = nullptr;  // the library this frame's ranking came from
  int select_idx_[kMaxRetrievalCandidates] = {};
  float select_iou_[kMaxRetrievalCandidates] = {};
  int select_n_ = 0;
  int selecting_ = -1;  // next exemplar to try, -1: no phase
  Candidate select_scored_[kMaxTopK] = {};    // the top k scored with the exemplar being tried
  Candidate select_best_top_[kMaxTopK] = {};  // ... with the best exemplar so far
  int select_best_ = -1;
  float select_best_lp_ = 0.0f;
  int completion_order_[kMaxTopK] = {};
  kernels::CompleteState completion_state_{};
  bool refining_ = false;  // the refinement phase has begun
  RefineState refine_state_{};
  int completed_step_[kMaxTopK] = {};  // the candidate (step) of each completed row
  // Parallel steps: the batch being scored (run_parallel).
  Candidate batch_[kMaxWorkers] = {};
  bool batch_skip_[kMaxWorkers] = {};
  Candidate* top_ = nullptr;
  Candidate mle_{};
  Result result_{};
};

}  // namespace hbeo
