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
#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"
#include "hbeo/model.h"

namespace hbeo {

constexpr int kMaxTopK = 16;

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
  int top_k = 8;               // candidates kept, 1..kMaxTopK
  bool means_first = false;    // first steps = mixture means, highest weight first
  // Ablation: add -w * (mean clipped absolute depth residual, median-aligned,
  // crop widths) to ln posterior (docs/runtime.md).
  bool depth_residual = false;
  float depth_residual_weight = 300.0f;
  float depth_residual_clip = 0.1f;  // crop widths
  float prior_eps = 1.0f;      // eps of the prior 1 / (e_R^4 + eps), paper eq. 8
  // Ablation: weight w of the silhouette term, ln p(r) - w ln(e_R^4 + eps);
  // 1 is the paper's eq. 10, 0 leaves the mixture alone (docs/runtime.md).
  float sdf_weight = 1.0f;
  // Pinhole views only (ignored for orthographic ones): render each candidate
  // through the crop's virtual pinhole camera, at the distance the input's
  // depth gives, instead of orthographically (docs/runtime.md). Off: the paper's
  // orthographic silhouette.
  bool perspective = false;
  // Ablation (posterior, likelihood and point-estimate modes, mdn head):
  // test-time mirroring.
  // The network also runs on the column-mirrored crop, which is the view of
  // the object mirrored across its lateral plane at pose F R M (docs/runtime.md).
  // The pose density becomes the equal mix of the two passes' mixtures, the
  // mirrored one read through r -> log(F exp(r) M) (with that map's Jacobian,
  // a ratio of Haar densities: docs/runtime.md); even steps sample the
  // first, odd steps the second (after the plain pass's means, with
  // means_first). The decoded occupancy and the class
  // probabilities are the mean of the two passes (the mirrored occupancy
  // mirrored back); Result::shape stays the unmirrored pass's coefficients.
  // The point estimate is the component mean, of both passes' 2K, where the
  // mixed density is highest.
  bool mirror_tta = false;
};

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

struct Candidate {
  float r_crop[3];   // sampled axis-angle, crop (virtual camera) frame
  float log_lik;     // ln p(r), paper eq. 3
  float e_r;         // paper eq. 7; -1 when not computed (likelihood mode)
  float log_post;    // ln p(r) - ln(e_R^4 + eps) (+ depth term if enabled)
  int step;          // step index that drew it
};

struct Pose {
  float r[3];  // axis-angle, |r| <= pi, real camera frame
  float R[9];  // row-major, p_cam = R p_obj
};

struct Result {
  Status status = Status::kNotReady;  // kOk, or kDeadline (result still valid)
  int steps_done = 0;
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
};

// 64-bit FNV-1a over every meaningful bit of a result (status, poses, class
// probabilities, shape coefficients, candidates): the golden tests' hash.
uint64_t result_hash(const Result& r, uint64_t h = 0xcbf29ce484222325ull);

// Where init puts each buffer (byte offsets from the 64-aligned arena start).
struct ArenaPlan {
  std::size_t act[2];        // ping-pong activations (max layer size)
  std::size_t head;          // head outputs
  std::size_t crop_mask;     // input crop mask (u8)
  std::size_t in_sdf;        // SDF of the input mask
  std::size_t shape;         // decoded shape, grid^3 floats
  std::size_t grid;          // kernels::VoxelGrid
  std::size_t sil;           // candidate silhouette (u8)
  std::size_t cand_depth;    // candidate depth (depth residual)
  std::size_t cand_sdf;      // candidate SDF
  std::size_t sdf_scratch;   // sdf_f32_u8 scratch
  std::size_t sdf_scratch_bytes;
  std::size_t in_depth;      // copy of the normalised input crop depth
  std::size_t top;           // kMaxTopK candidates
  std::size_t backend;       // XNNPACK operators and buffers (0 bytes if unused)
  std::size_t backend_bytes;
  std::size_t total;
};

// Plans the arena for a model; the codegen's kArenaBytes is plan.total for
// Backend::kReference. kBadModel for an invalid model.
Status plan_arena(const ModelDesc& model, Backend backend, ArenaPlan* plan);
std::size_t arena_bytes(const ModelDesc& model, Backend backend = Backend::kReference);

class Estimator {
 public:
  Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;
  ~Estimator();

  // arena must be 64-byte aligned, at least arena_bytes(model) long, and
  // outlive the estimator (the destructor releases XNNPACK operators in it).
  Status init(void* arena, std::size_t arena_size, const ModelDesc* model,
              const Options& options = Options());
  // Adapter, network, shape decode, mixture, input SDF; resets the candidates.
  // known_shape (optional): the object's own occupancy grid (the model's grid
  // size, canonical frame of kernels/raycast.h), for a caller that knows the
  // instance (a CAD model): the verifier raycasts it instead of the decoded
  // shape. Build it with kernels::voxel_grid_build_u8. It is copied; the
  // network's shape coefficients are still reported.
  // A grid of another size or without an occupied voxel -> kInvalidArgument.
  Status begin(const View& view, uint64_t seed, int budget_steps,
               const kernels::VoxelGrid* known_shape = nullptr);
  // One candidate. kBudgetExhausted once the budget is spent.
  Status step();
  // Steps until the budget of begin() is spent or, after the first step, the
  // caller's clock reaches deadline_ns (then kDeadline; the result is valid).
  Status run(ClockFn clock = nullptr, void* clock_ctx = nullptr,
             uint64_t deadline_ns = 0);
  // Best so far; valid at any moment after begin().
  const Result& result() const { return result_; }
  // begin + run, result copied to *out.
  Status estimate(const View& view, const Budget& budget, uint64_t seed,
                  Result* out);

  // Message of the last failure (static text, never null).
  const char* message() const { return message_; }
  const ModelDesc* model() const { return model_; }
  const Options& options() const { return opt_; }
  std::size_t arena_used() const { return plan_.total; }
  // Bytes the XNNPACK network really took of its (upper-bound) region.
  std::size_t backend_bytes_used() const { return backend_used_; }
  // Network outputs of the last begin() (head layout of docs/weights-format.md).
  const float* head_outputs() const { return head_; }
  // Network input of the last begin(): the adapter's input x input crop.
  const float* input_crop() const { return in_depth_; }
  const kernels::Gmm3& mixture() const { return gmm_; }
  // Options::mirror_tta: the mirrored pass's mixture, in the mirrored crop's
  // frame (k = 0 without the option).
  const kernels::Gmm3& mirror_mixture() const { return gmm_mirror_; }
  const kernels::AdapterInfo& adapter_info() const { return info_; }
  // The candidate the last step() drew (step = -1 before the first); the
  // evaluation's oracle baselines need every candidate, not only the top k.
  const Candidate& last_candidate() const { return last_; }

 private:
  Status fail(Status s, const char* why);
  Status run_network();
  void candidate_pose(int step, float r[3], float* log_lik);
  float log_density(const float r[3]) const;
  void insert_top(const Candidate& c);
  void publish();

  const ModelDesc* model_ = nullptr;
  Options opt_;
  ArenaPlan plan_{};
  uint8_t* arena_ = nullptr;
  bool ready_ = false;   // init succeeded
  bool begun_ = false;   // begin succeeded
  bool pinhole_ = false;  // the view of the last begin() came from a pinhole camera
  const char* message_ = "not initialised";

  float* act_[2] = {nullptr, nullptr};
  float* head_ = nullptr;
  uint8_t* crop_mask_ = nullptr;
  float* in_sdf_ = nullptr;
  float* shape_ = nullptr;
  kernels::VoxelGrid* grid_ = nullptr;
  uint8_t* sil_ = nullptr;
  float* cand_depth_ = nullptr;
  float* cand_sdf_ = nullptr;
  void* sdf_scratch_ = nullptr;
  float* in_depth_ = nullptr;
  Candidate* top_ = nullptr;
  void* backend_ = nullptr;
  std::size_t backend_used_ = 0;

  kernels::AdapterInfo info_{};
  kernels::Gmm3 gmm_{};
  kernels::Gmm3 gmm_mirror_{};  // Options::mirror_tta: the mirrored pass's mixture
  int order_[kernels::kGmmMaxComponents] = {};  // components by weight, descending
  uint64_t seed_ = 0;
  int budget_ = 0;
  int steps_ = 0;
  int n_top_ = 0;
  Candidate mle_{};
  Candidate last_{};
  float point_r_[3] = {0, 0, 0};
  float in_depth_min_ = 0.0f;
  Result result_{};
};

}  // namespace hbeo
