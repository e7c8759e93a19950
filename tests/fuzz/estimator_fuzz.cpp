// libFuzzer target: hbeo::Estimator on the committed default model. Every
// mode and option combination (means_first, depth_residual, perspective,
// rectify, mirror_tta, top_k, raw option floats), both backends (XNNPACK where built),
// an optional known shape (valid or malformed), then begin() and a few
// step()/run() calls on an arbitrary view. The arena is allocated at exactly
// arena_bytes(model, backend), so ASan reports any access past it. Every
// result with status kOk or kDeadline passes the pose check
// (tests/common/pose_check.h); call order is checked too (step before begin,
// after a failed begin and after the budget).
//
// Input layout (little-endian; bytes past the end read as 0):
//   u8  mode      bits0-1 Mode (0 posterior, 1 likelihood, 2 point, 3 uniform)
//                 bit2 Backend::kXnnpack, bit3 means_first, bit4 depth_residual,
//                 bit5 perspective, bit6 mirror_tta, bit7 raw option floats follow
//   u8  top_k     top_k = v % 18          (0 and 17 are invalid)
//   u8  steps     budget = 1 + (v & 7); bit3: run() with a fake clock that
//                 counts its calls, deadline = v >> 4; else step() by step()
//   u32 seed      also Options::refine_steps = seed >> 28 (0..15), with
//                 refine_completed from bit 27 and retrieval_candidates
//                 from bits 24-26 (0..7; the default model's shape library)
//                 and top_k_separation_deg = 30 * (bits 16-18) (210: invalid)
//   u8  kflags    bit0 known shape: a box from 6 x u8 below (each mod grid);
//                 bit1 a bit beyond the grid in it; bit2 grid size + 1;
//                 bit3 Options::completion; bits4-5 Options::workers - 1 (a
//                 serial hook that runs each batch backwards on scattered
//                 workers; run() only); bit6 Options::rectify;
//                 bit7 Options::pose_classes_only
//   [4 x f32]     prior_eps, sdf_weight, depth_residual_weight,
//                 depth_residual_clip (raw bits; mode bit7 only)
//   [6 x u8]      x0 y0 z0 x1 y1 z1 of the box (kflags bit0 only)
//   image         tests/fuzz/fuzz_view.h
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "common/pose_check.h"
#include "default_model.h"
#include "fuzz_view.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"

namespace k = hbeo::kernels;
namespace model = hbeo::models::default_model;
using hbeo::Status;

namespace {

// What the failing input decoded to, for the report.
struct Context {
  const hbeo::Options* opt = nullptr;
  const hbeo::View* view = nullptr;
  int budget = 0;
  uint64_t seed = 0;
  bool known = false;
} g_ctx;

void print_pose(const char* name, const hbeo::Pose& p) {
  std::fprintf(stderr, "  %s r = (%g, %g, %g) R = [%g %g %g; %g %g %g; %g %g %g]\n", name, p.r[0],
               p.r[1], p.r[2], p.R[0], p.R[1], p.R[2], p.R[3], p.R[4], p.R[5], p.R[6], p.R[7],
               p.R[8]);
}

[[noreturn]] void fail(const char* what, const char* why, const hbeo::Result* r = nullptr) {
  std::fprintf(stderr, "estimator_fuzz: %s: %s\n", what, why);
  if (g_ctx.opt != nullptr) {
    const hbeo::Options& o = *g_ctx.opt;
    std::fprintf(stderr,
                 "  mode %d backend %d top_k %d means_first %d depth_residual %d perspective %d rectify %d "
                 "mirror_tta %d prior_eps %g sdf_weight %g dr_weight %g dr_clip %g\n",
                 int(o.mode), int(o.backend), o.top_k, o.means_first, o.depth_residual,
                 o.perspective, o.rectify, o.mirror_tta, o.prior_eps, o.sdf_weight, o.depth_residual_weight,
                 o.depth_residual_clip);
  }
  if (g_ctx.view != nullptr) {
    const hbeo::View& v = *g_ctx.view;
    std::fprintf(stderr, "  view %dx%d %s camera fx %g fy %g cx %g cy %g ortho %d; budget %d seed %llu known_shape %d\n",
                 v.image.width, v.image.height, v.image.depth_mm ? "mm" : "m", v.camera.fx,
                 v.camera.fy, v.camera.cx, v.camera.cy, v.camera.orthographic, g_ctx.budget,
                 static_cast<unsigned long long>(g_ctx.seed), g_ctx.known);
  }
  if (r != nullptr) {
    std::fprintf(stderr, "  status %d steps_done %d n_top %d\n", int(r->status), r->steps_done,
                 r->n_top);
    print_pose("map", r->map);
    print_pose("mle", r->mle);
    for (int i = 0; i < r->n_top; ++i)
      std::fprintf(stderr, "  top[%d] r_crop (%g, %g, %g) log_lik %g e_r %g log_post %g step %d\n",
                   i, r->top[i].r_crop[0], r->top[i].r_crop[1], r->top[i].r_crop[2],
                   r->top[i].log_lik, r->top[i].e_r, r->top[i].log_post, r->top[i].step);
    std::fprintf(stderr, "  ray_R [%g %g %g; %g %g %g; %g %g %g]\n", r->ray_R[0], r->ray_R[1],
                 r->ray_R[2], r->ray_R[3], r->ray_R[4], r->ray_R[5], r->ray_R[6], r->ray_R[7],
                 r->ray_R[8]);
  }
  std::abort();
}

void check(const hbeo::Result& r, const char* when) {
  if (const char* why = hbeo_test::check_result(r)) fail(when, why, &r);
}

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};

uint64_t count_clock(void* ctx) { return ++*static_cast<uint64_t*>(ctx); }

// A valid ParallelFor: every index once, last first, workers scattered.
void reverse_for(void* ctx, int n, hbeo::ParallelTask task, void* task_ctx) {
  const int W = *static_cast<int*>(ctx);
  for (int i = n - 1; i >= 0; --i) task(task_ctx, i, (i * 5 + 3) % W);
}
int g_workers = 1;

k::VoxelGrid g_shape;  // 34 KiB: static, not on the fuzzer's stack

// Options::top_k_separation_deg: the sampling steps keep the top k pairwise
// at least the angle apart (a hair less for the trace's rounding).
void check_separation(const hbeo::Result& r, float sep) {
  if (!(sep > 0.0f)) return;
  for (int i = 0; i < r.n_top; ++i)
    for (int j = i + 1; j < r.n_top; ++j) {
      float a[9], b[9];
      k::so3_exp(r.top[i].r_crop, a);
      k::so3_exp(r.top[j].r_crop, b);
      if (k::so3_geodesic_deg(a, b) < sep - 0.05f) fail("separation", "two top candidates closer than the angle");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  hbeo_fuzz::Reader rd{data, size};
  const uint8_t mflags = rd.u8();
  hbeo::Options opt = hbeo::Options::paper();
  opt.mode = static_cast<hbeo::Mode>(mflags & 3);
  opt.backend = (mflags & 4) ? hbeo::Backend::kXnnpack : hbeo::Backend::kReference;
  opt.means_first = mflags & 8;
  opt.depth_residual = mflags & 16;
  opt.perspective = mflags & 32;
  opt.mirror_tta = mflags & 64;
  opt.top_k = rd.u8() % 18;
  const uint8_t sflags = rd.u8();
  const int budget = 1 + (sflags & 7);
  const bool use_clock = sflags & 8;
  const uint64_t deadline = sflags >> 4;
  const uint64_t seed = rd.u32();
  opt.refine_steps = int(seed >> 28);  // dropped by init where it does not apply
  opt.refine_completed = (seed >> 27) & 1;
  opt.retrieval_candidates = int((seed >> 24) & 7);
  opt.top_k_separation_deg = 30.0f * float((seed >> 16) & 7);
  const uint8_t kflags = rd.u8();
  opt.completion = kflags & 8;  // dropped by init where it does not apply
  opt.rectify = kflags & 64;
  opt.pose_classes_only = kflags & 128;
  g_workers = 1 + ((kflags >> 4) & 3);
  opt.workers = g_workers;
  opt.parallel_for = g_workers > 1 ? &reverse_for : nullptr;
  opt.parallel_ctx = &g_workers;
  if (mflags & 128) {
    opt.prior_eps = rd.f32();
    opt.sdf_weight = rd.f32();
    opt.depth_residual_weight = rd.f32();
    opt.depth_residual_clip = rd.f32();
  }
  const k::VoxelGrid* known = nullptr;
  if (kflags & 1) {
    const int g = model::kModel.grid;
    int b[6];
    for (int& v : b) v = rd.u8() % g;
    std::memset(&g_shape, 0, sizeof g_shape);
    g_shape.g = g;
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x)
          if (x >= b[0] && x <= b[3] && y >= b[1] && y <= b[4] && z >= b[2] && z <= b[5]) {
            g_shape.rows[z * g + y] |= uint64_t(1) << x;
            ++g_shape.occupied;
          }
    if (kflags & 2) g_shape.rows[0] |= uint64_t(1) << g;
    if (kflags & 4) g_shape.g = g + 1;
    known = &g_shape;
  }
  hbeo_fuzz::FuzzImage fi;
  hbeo_fuzz::decode_image(rd, &fi);
  hbeo::View view;
  view.image = fi.img;
  view.camera = fi.cam;

  g_ctx = Context{&opt, &view, budget, seed, known != nullptr};

  std::size_t bytes = hbeo::arena_bytes(model::kModel, opt.backend, opt.workers);
  const bool no_backend = bytes == 0;  // XNNPACK not built
  if (no_backend) bytes = model::kArenaBytes;
  void* raw = nullptr;
  if (posix_memalign(&raw, 64, bytes) != 0) return 0;
  std::unique_ptr<void, FreeDeleter> arena(raw);

  hbeo::Estimator est;
  Status s = est.init(arena.get(), bytes, &model::kModel, opt);
  if (no_backend && s == Status::kOk) fail("init", "kOk for XNNPACK in a build without it");
  if (s != Status::kOk) return 0;
  if (est.step() != Status::kNotReady) fail("step before begin", "not kNotReady");

  s = est.begin(view, seed, budget, known);
  if (s == Status::kPoseUnsupported) {
    // Only for a class the model marks, with the option on, and never a pose.
    const hbeo::Result& r = est.result();
    if (!opt.pose_classes_only) fail("begin", "kPoseUnsupported with pose_classes_only off");
    if (r.status != s) fail("begin", "kPoseUnsupported with another result status");
    if (r.class_id < 0 || r.class_id >= model::kModel.n_classes ||
        !(model::kModel.no_pose_classes >> r.class_id & 1u))
      fail("begin", "kPoseUnsupported for a class the model gives a pose for");
    if (r.n_top != 0 || r.steps_done != 0) fail("begin", "kPoseUnsupported with candidates");
  }
  if (s != Status::kOk) {
    if (est.step() != Status::kNotReady) fail("step after a failed begin", "not kNotReady");
    return 0;
  }
  check(est.result(), "after begin");
  const int steps = opt.mode == hbeo::Mode::kPointEstimate ? 1 : budget;
  if (use_clock) {
    uint64_t calls = 0;
    s = est.run(count_clock, &calls, deadline);
    // The contract (estimator.h): kOk comes with a pose; kDeadline leaves the
    // best so far (kDeadline) or, when nothing was scored, kNoCandidate;
    // kNoCandidate when the budget ran out without a pose.
    if (s != Status::kOk && s != Status::kDeadline && s != Status::kNoCandidate)
      fail("run", "neither kOk, kDeadline nor kNoCandidate");
    const Status rs = est.result().status;
    if (s == Status::kOk && rs != Status::kOk) fail("run", "kOk returned without a pose");
    if (s == Status::kDeadline && rs != Status::kDeadline && rs != Status::kNoCandidate)
      fail("run", "kDeadline returned with another result status");
    if (s == Status::kNoCandidate && rs != Status::kNoCandidate)
      fail("run", "kNoCandidate returned with another result status");
    check(est.result(), "after run");
  } else {
    for (int i = 0; i < steps; ++i) {
      s = est.step();
      if (s != Status::kOk) fail("step", "not kOk within the budget");
      check(est.result(), "after step");
      check_separation(est.result(), opt.top_k_separation_deg);
    }
    if (est.result().steps_done != steps) fail("step", "steps_done differs from the steps run");
    // The selection or the completion phase (one step per exemplar or top
    // candidate at most), then the refinement's moves.
    for (int i = 0; i < hbeo::kMaxTopK + est.options().retrieval_candidates + est.options().refine_steps; ++i) {
      if (est.step() != Status::kOk) break;
      check(est.result(), "after a selection, completion or refinement step");
    }
  }
  // Every move of the refinement ran once a pose was found (and no deadline cut it).
  if (est.result().status == Status::kOk && !(use_clock && s == Status::kDeadline) &&
      est.result().refine_steps != est.options().refine_steps)
    fail("refinement", "refine_steps differs from Options::refine_steps");
  if (est.step() != Status::kBudgetExhausted && !(use_clock && s == Status::kDeadline))
    fail("step after the budget", "not kBudgetExhausted");
  // A known shape has no completion phase (estimator.h, begin()).
  if (known != nullptr && est.result().completion_steps != 0)
    fail("completion", "completion steps with a known shape");
  // Shape retrieval: never with a known shape, never more exemplars than
  // asked for, and a picked exemplar replaces the completion.
  const hbeo::Result& rr = est.result();
  if (known != nullptr && (rr.retrieval_steps != 0 || rr.exemplar != -1))
    fail("retrieval", "shape retrieval with a known shape");
  if (rr.retrieval_steps > est.options().retrieval_candidates)
    fail("retrieval", "more selection steps than Options::retrieval_candidates");
  if (rr.exemplar >= 0 && (rr.completion_steps != 0 || rr.exemplar_iou <= 0.0f || rr.exemplar_iou > 1.0f))
    fail("retrieval", "an exemplar with completion steps or an IoU outside (0, 1]");
  return 0;
}
