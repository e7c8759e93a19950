// The parts of one anytime step, composed once at Estimator::init from the
// Options (docs/runtime.md, "Structure"):
//
//   proposal  ->  renderer (renderer.h)  ->  verifier terms  ->  top k
//   draws r       silhouette, depth, SDF      add to ln posterior
//
// A proposal is at most one prefix (the first prefix_steps steps) and one
// source; a verifier is an ordered list of scoring terms, each adding its
// score to the candidate's ln posterior. A new proposal or term is one
// function here (proposal.cpp / verifier.cpp) and one line where they are
// composed (compose_proposal / compose_verifier).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"
#include "hbeo/model.h"
#include "hbeo/options.h"

namespace hbeo {

struct Candidate {
  float r_crop[3];   // sampled axis-angle, crop (virtual camera) frame
  float log_lik;     // ln p(r), paper eq. 3
  float e_r;         // paper eq. 7; -1 when not computed (likelihood mode, or pruned)
  float log_post;    // ln p(r) - ln(e_R^4 + eps) (+ depth term if enabled); -inf if pruned
  int step;          // step index that drew it
  // false: not rendered, because its ln posterior could not reach the top k
  // whatever the render (exact pruning, Estimator::step), or never scored
  // (likelihood mode). Not part of result_hash.
  bool scored;
  // Shape-completion fit residual (Options::completion); -1 when not
  // computed, +inf when the completion failed. Not part of result_hash.
  float completion = -1.0f;
};

// The pose density of one frame: the mixture of the plain network pass and,
// with test-time mirroring, the mirrored pass's (its own crop's frame).
struct PoseDensity {
  kernels::Gmm3 pass[2];
  int n_passes = 0;
};
// ln p(r), paper eq. 3; with two passes ln(p_1(r)/2 + p_2(r')/2 h(|r|)/h(|r'|)),
// r' = the lateral mirror of r and h the Haar density in axis-angle.
float log_density(const PoseDensity& d, const float r[3]);

// ---------------------------------------------------------------- proposal
struct ProposalContext {
  const PoseDensity* density;
  const int* order;       // the plain pass's components by weight, highest first
  const float* point_r;   // the regression head's pose (regression models)
  uint64_t seed;
};
using DrawFn = void (*)(const ProposalContext& ctx, int step, float r[3]);

struct Proposal {
  DrawFn prefix = nullptr;  // steps 0 .. prefix_steps-1
  int prefix_steps = 0;
  DrawFn source = nullptr;  // every other step
  const char* name = "";
};
// kInvalidArgument with *why for options the model cannot serve.
Status compose_proposal(const Options& o, const ModelDesc& m, Proposal* out, const char** why);
void propose(const Proposal& p, const ProposalContext& ctx, int step, float r[3]);

// ---------------------------------------------------------------- verifier
// One candidate's render next to the input crop (all size x size).
struct ScoreInput {
  int px = 0;
  const uint8_t* in_mask = nullptr;   // the crop mask
  const float* in_depth = nullptr;    // the normalised crop depth
  const float* in_sdf = nullptr;      // the crop mask's SDF
  const uint8_t* silhouette = nullptr;
  const float* depth = nullptr;       // the render's raw camera z (needs_depth) ...
  float depth_near = 0;               // ... and its nearest hit: normalized_depth() of both
                                      // is the adapter's normalisation (kernels/depth.h)
  const float* sdf = nullptr;         // (needs_sdf)
  kernels::OrthoFit fit{};
  float* scratch[2] = {nullptr, nullptr};  // px floats each, free for a term
};

struct ScoreTerm;
using TermFn = void (*)(const ScoreTerm& t, const ScoreInput& in, Candidate* c);
struct ScoreTerm {
  TermFn apply = nullptr;
  float weight = 0, param = 0;  // the term's own parameters (verifier.cpp)
  const char* name = "";
  float max_score = 0;          // the most it can add to ln posterior, whatever the render
};

constexpr int kMaxScoreTerms = 4;
struct Verifier {
  ScoreTerm term[kMaxScoreTerms];
  int n_terms = 0;
  bool renders = false;      // false: the candidate is not rendered (likelihood mode)
  bool needs_sdf = false;    // some term reads ScoreInput::sdf
  bool needs_depth = false;  // some term reads ScoreInput::depth
  bool perspective = false;  // pinhole views render through the crop's camera
  bool prior_only = false;   // ln posterior starts at 0, not ln p(r) (uniform baseline)
  float max_score = 0;       // sum of the terms' max_score: ln posterior <= start + max_score
};
Status compose_verifier(const Options& o, Verifier* out, const char** why);
// Adds every term's score to c->log_post, in order.
void verify(const Verifier& v, const ScoreInput& in, Candidate* c);

// ---------------------------------------------------------------- completion
// The shape-completion re-ranking of the top k after the last step
// (Options::completion), composed at init.
struct Completion {
  bool enabled = false;
  float lambda = 0, weight = 0;
};
Status compose_completion(const Options& o, const ModelDesc& m, Completion* out, const char** why);

// What one candidate's completion reads and where it works: the input crop
// (depth, mask, its pixel classes from kernels::complete_pixel_classes), the
// shape the candidate is rendered with, the model's subspace and Gram
// (kernels::complete_gram), the prior coefficients; every buffer the
// caller's (the arena's).
struct CompletionInput {
  int size = 0;
  const float* in_depth = nullptr;
  const uint8_t* in_mask = nullptr;
  const uint8_t* classes = nullptr;
  const kernels::VoxelGrid* shape = nullptr;
  float margin = 0;
  const ModelDesc* model = nullptr;
  const void* gram = nullptr;   // kernels::CompleteGram
  const float* prior = nullptr; // shape_dim coefficients
  uint8_t* silhouette = nullptr;  // size^2
  float* depth = nullptr;         // size^2
  float* align_scratch = nullptr; // size^2
  uint8_t* n_occ = nullptr;       // (grid / 2)^3
  uint8_t* n_free = nullptr;      // (grid / 2)^3
  float* solve_scratch = nullptr; // kernels::complete_work_floats(shape_dim)
  std::size_t solve_floats = 0;
  void* state = nullptr;          // kernels::CompleteState, reset per estimate
};
// The fit residual of one candidate (crop-frame rotation R), solved from
// the state the previous candidate left (kernels::complete_solve_next); +inf
// when it cannot be computed (no render, no overlap, a failed solve).
// coeff (may be null): receives the completed coefficients (shape_dim floats).
float completion_residual(const Completion& c, const CompletionInput& in, const float R[9],
                          float* coeff = nullptr);
// The order the top k are completed in: from top[0], each next the nearest
// unvisited (axis-angle distance, first on ties), so that consecutive
// candidates share most labels.
void completion_order(const Candidate* top, int n, int* order);
// Re-ranks top[0..n) by the residuals (set on each candidate): stable, so
// ties keep their order.
void completion_rerank(const Completion& c, Candidate* top, int n);
// With a completion weight: ln posterior -= weight * the candidate's residual
// (a candidate without one, completion -1, keeps it). What the re-ranking
// ranks by, and what a re-scored or moved candidate is compared with.
void completion_penalise(const Completion& c, Candidate* x);

// ---------------------------------------------------------------- refinement
// Local refinement of the answer (Options::refine_steps), after the sampling
// steps and the completion phase: a compass search on SO(3) around the MAP.
// Each step rotates the current MAP by +-delta about one crop-frame axis
// (x, y: out of the image plane; z: about the viewing ray), renders and
// scores that pose like a sampled candidate, and keeps it if its ln
// posterior is higher. A move that gains is tried again; after six moves
// in a row that do not gain, delta halves. Composed at init.
struct Refinement {
  int steps = 0;        // 0: off
  float delta0 = 0;     // first step size, radians
  bool completed = false;  // raycast the MAP's completed shape
};
Status compose_refinement(const Options& o, Refinement* out, const char** why);

// The search's state in one frame (reset at the phase's start).
struct RefineState {
  int done = 0;      // steps taken
  int dir = 0;       // next move: axis dir / 2, sign (dir % 2 ? - : +)
  int misses = 0;    // moves in a row that did not gain
  float delta = 0;   // current step size, radians
};
void refine_reset(const Refinement& f, RefineState* s);
// The pose the next move tries: exp(+-delta e_axis) exp(r), as axis-angle.
void refine_move(const RefineState& s, const float r[3], float out[3]);
// After the move was scored: gained (kept) or not.
void refine_update(RefineState* s, bool gained);

}  // namespace hbeo
