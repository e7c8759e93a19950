// The arena plan (estimator.h): every buffer with its lifetime, laid out by a
// greedy first-fit planner so that buffers never live at the same time
// share bytes.
#include <cstddef>

#include "hbeo/estimator.h"
#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/sdf.h"
#include "runtime_internal.h"

namespace hbeo {
namespace {

constexpr std::size_t kAlign = 64;
std::size_t up(std::size_t x) { return (x + kAlign - 1) / kAlign * kAlign; }

bool overlap(const ArenaBuffer& a, const ArenaBuffer& b) {
  return a.first <= b.last && b.first <= a.last;
}

// Largest first (ties: lower index), each at the lowest 64-aligned offset
// that no placed buffer of an overlapping lifetime covers.
void place_all(ArenaPlan* p) {
  bool placed[kArenaBufs] = {};
  for (;;) {
    int pick = -1;
    for (int i = 0; i < kArenaBufs; ++i)
      if (p->buf[i].name != nullptr && !placed[i] &&
          (pick < 0 || p->buf[i].bytes > p->buf[pick].bytes))
        pick = i;
    if (pick < 0) break;
    ArenaBuffer& b = p->buf[pick];
    std::size_t at = 0;
    for (bool moved = true; moved;) {
      moved = false;
      for (int j = 0; j < kArenaBufs; ++j) {
        const ArenaBuffer& o = p->buf[j];
        if (!placed[j] || !overlap(b, o)) continue;
        if (at < o.offset + o.bytes && o.offset < at + b.bytes) {
          at = up(o.offset + o.bytes);
          moved = true;
        }
      }
    }
    b.offset = at;
    placed[pick] = true;
    if (at + b.bytes > p->total) p->total = at + b.bytes;
  }
}

}  // namespace

Status plan_arena(const ModelDesc& m, Backend backend, ArenaPlan* p, int workers) {
  if (p == nullptr) return Status::kInvalidArgument;
  *p = ArenaPlan{};
  if (workers < 1 || workers > kMaxWorkers) return Status::kInvalidArgument;
  const char* why = nullptr;
  Status s = validate_model(&m, &why);
  if (!ok(s)) return s;
  if (backend != Backend::kReference && backend != Backend::kXnnpack) return Status::kInvalidArgument;

  const int L = m.n_layers;
  p->phase_decode = kPhaseLayer0 + L;
  p->phase_input = p->phase_decode + 1;
  p->phase_steps = p->phase_input + 1;
  p->phase_refine = p->phase_steps + 1;
  const int steps = p->phase_steps;
  // The refinement (Options::refine_steps) renders and scores like a step,
  // serially: worker 0's buffers, the frame (read by FrameState after the
  // estimate) and what init builds (the completion Gram, the XNNPACK
  // region) live on into its phase; the other workers' scratch and the
  // completion's labels and solve do not, so the completed shape's
  // occupancy shares their bytes.
  const int refine = p->phase_refine;
  const std::size_t px = std::size_t(m.input) * m.input;
  const std::size_t vox = std::size_t(m.grid) * m.grid * m.grid;
  const std::size_t f = sizeof(float);
  auto def = [&](int b, const char* name, std::size_t bytes, int first, int last) {
    p->buf[b] = ArenaBuffer{name, 0, up(bytes), first, last};
  };
  def(kBufCropDepth, "crop depth", px * f, kPhaseAdapt, refine);
  def(kBufCropMask, "crop mask", px, kPhaseAdapt, refine);
  // The adapter's own crop of a pinhole view while the network reads the
  // rectified one (Options::rectify).
  def(kBufViewDepth, "pinhole crop depth (rectify)", px * f, kPhaseAdapt, refine);
  def(kBufViewMask, "pinhole crop mask (rectify)", px, kPhaseAdapt, refine);
  def(kBufHead, "head outputs", std::size_t(model_head_outputs(m)) * f, kPhaseLayer0 + L - 1, refine);
  // Written after the mirrored pass; the density, the class probabilities
  // (candidate reset) and FrameState::head_mirror read it after decode.
  def(kBufHeadMirror, "head outputs, mirrored pass", std::size_t(model_head_outputs(m)) * f,
      kPhaseLayer0, refine);
  def(kBufOccupancy, "decoded occupancy", vox * f, p->phase_decode, p->phase_decode);
  def(kBufOccupancyMirror, "decoded occupancy, mirrored pass", vox * f, p->phase_decode,
      p->phase_decode);
  def(kBufGrid, "voxel grid", sizeof(kernels::VoxelGrid), p->phase_decode, refine);
  def(kBufInputSdf, "input SDF", px * f, p->phase_input, refine);
  def(kBufSdfScratch, "SDF scratch", kernels::sdf_scratch_bytes(m.input, m.input), p->phase_input,
      refine);
  def(kBufTop, "top candidates", std::size_t(kMaxTopK) * sizeof(Candidate), p->phase_input, refine);
  def(kBufSilhouette, "candidate silhouette", px, steps, refine);
  def(kBufCandDepth, "candidate depth", px * f, steps, refine);
  def(kBufCandSdf, "candidate SDF", px * f, steps, refine);
  def(kBufResidual, "depth residual", px * f, steps, refine);
  def(kBufResidualSort, "depth residual, median copy", px * f, steps, refine);
  // Workers 1.. each get the five candidate buffers and an SDF scratch of
  // their own (worker 0 uses the ones above).
  p->workers = workers;
  p->worker_bytes = up(px) + 4 * up(px * f) + up(kernels::sdf_scratch_bytes(m.input, m.input));
  if (workers > 1)
    def(kBufWorkers, "step scratch, workers 1..", std::size_t(workers - 1) * p->worker_bytes, steps, steps);
  // Shape completion (Options::completion): the model's Gram is built at
  // init and read by every estimate's completion, after the last step.
  if (m.shape_dim <= kernels::kCompleteMaxDim && m.grid % 2 == 0) {
    const std::size_t blocks = std::size_t(m.grid / 2) * (m.grid / 2) * (m.grid / 2);
    def(kBufCompleteGram, "completion Gram", sizeof(kernels::CompleteGram), kPhaseAdapt, refine);
    // Used by init only, before any estimate: it may share bytes with
    // anything that starts after the adapter.
    def(kBufCompleteGramScratch, "completion Gram scratch (init)", kernels::complete_gram_scratch_bytes(),
        kPhaseAdapt, kPhaseAdapt);
    // Two label sets: the candidate's, and the last one's the solve state holds.
    def(kBufCompleteLabels, "completion labels", 4 * blocks, steps, steps);
    def(kBufCompleteClasses, "completion pixel classes", px, steps, steps);
    def(kBufCompleteSolve, "completion solve",
        kernels::complete_solve_scratch_floats(m.shape_dim) * f, steps, steps);
    // Each top candidate's completed coefficients, and the MAP's completed
    // shape decoded from them for the refinement (Options::refine_completed).
    def(kBufCompleteCoeff, "completed coefficients", std::size_t(kMaxTopK) * m.shape_dim * f, steps, refine);
    def(kBufCompletedOccupancy, "completed shape's occupancy", vox * f, refine, refine);
  }
  // Layer i's output lives while layer i writes it and layer i + 1 reads it.
  for (int i = 0; i + 1 < L; ++i) {
    const LayerDesc& l = m.layers[i];
    def(kBufLayer0 + i, "layer output", std::size_t(l.out_h) * l.out_w * l.out_c * f,
        kPhaseLayer0 + i, kPhaseLayer0 + i + 1);
  }
  if (backend == Backend::kXnnpack) {
    const std::size_t bytes = detail::xnn_net_bytes(m);
    if (bytes == 0) return Status::kBackendError;
    def(kBufBackend, "XNNPACK network", bytes, kPhaseAdapt, refine);
  }
  place_all(p);
  return Status::kOk;
}

std::size_t arena_bytes(const ModelDesc& m, Backend backend, int workers) {
  ArenaPlan p;
  return ok(plan_arena(m, backend, &p, workers)) ? p.total : 0;
}

}  // namespace hbeo
