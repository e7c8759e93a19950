// Local refinement of the answer (Options::refine_steps; pipeline.h): a
// compass search on SO(3) around the MAP, one rendered pose per step.
#include "hbeo/kernels/so3.h"
#include "hbeo/pipeline.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;

using detail::finite;
using detail::refuse;

namespace {
constexpr int kMoves = 6;  // +-x, +-y, +-z
}  // namespace

Status compose_refinement(const Options& o, Refinement* f, const char** why) {
  const char* unused = nullptr;
  if (why == nullptr) why = &unused;
  *f = Refinement{};
  if (o.refine_steps < 0 || o.refine_steps > kMaxRefineSteps)
    return refuse(why, "init: refine_steps out of 0..kMaxRefineSteps");
  if (o.refine_steps == 0) return Status::kOk;
  if (!finite(o.refine_step_deg) || !(o.refine_step_deg > 0.0f) || o.refine_step_deg > 45.0f)
    return refuse(why, "init: refine_step_deg must be in (0, 45]");
  // Estimator::init drops it where nothing is rendered (applicable()); a
  // caller composing by hand gets the reason.
  if (o.mode != Mode::kPosterior && o.mode != Mode::kUniformSdf)
    return refuse(why, "init: refinement needs a mode that renders (posterior or uniform)");
  f->steps = o.refine_steps;
  f->delta0 = o.refine_step_deg * (3.14159265358979f / 180.0f);
  f->completed = o.refine_completed && o.completion;
  return Status::kOk;
}

void refine_reset(const Refinement& f, RefineState* s) {
  *s = RefineState{};
  s->delta = f.delta0;
}

void refine_move(const RefineState& s, const float r[3], float out[3]) {
  float w[3] = {0.0f, 0.0f, 0.0f};
  w[s.dir / 2] = s.dir % 2 != 0 ? -s.delta : s.delta;
  float D[9], R[9], M[9], t[3];
  k::so3_exp(w, D);
  k::so3_exp(r, R);
  k::so3_mul(D, R, M);  // crop-frame axes: left multiplication
  k::so3_log(M, t);
  k::so3_wrap(t, out);
}

void refine_update(RefineState* s, bool gained) {
  ++s->done;
  if (gained) {
    s->misses = 0;  // the same move again
    return;
  }
  s->dir = (s->dir + 1) % kMoves;
  if (++s->misses == kMoves) {
    s->misses = 0;
    s->delta *= 0.5f;
  }
}

}  // namespace hbeo
