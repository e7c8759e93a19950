// Runtime benchmarks, one thread, on the generated default model and the
// committed sample frames (firmware_demo/frames):
//   net/hbeo_ref, net/xnnpack      the network alone (reference kernels / XNNPACK)
//   raycast/<kind>/32to64[/ref]    the step's raycaster (ref: the scalar walker);
//                                  pinhole: pass 2 of pinhole_fitted alone
//   step/posterior                 one anytime step: sample, raycast, SDF, score
//   estimate/<mode>/N<steps>       a whole estimate (adapter, net, decode, steps)
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "default_model.h"
#include "frame.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/raycast.h"
#include "bench_frames.h"
#include "thread_pool.h"
#if defined(HBEO_HAVE_XNNPACK)
#include "hbeo/kernels/xnn_backend.h"
#endif

namespace {

namespace model = hbeo::models::default_model;
namespace k = hbeo::kernels;

alignas(64) uint8_t g_arena[model::kArenaBytes];

using hbeo::bench::frames;

// Largest activation of the default network, for the ping-pong buffers.
std::size_t max_act() {
  std::size_t m = std::size_t(model::kModel.input) * model::kModel.input;
  for (int i = 0; i < model::kModel.n_layers; ++i) {
    const hbeo::LayerDesc& l = model::kLayers[i];
    m = std::max(m, std::size_t(l.out_h) * l.out_w * l.out_c);
  }
  return m;
}

void BM_net_ref(benchmark::State& st) {
  std::vector<float> a(max_act(), 0.1f), b(max_act());
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = float(i % 97) * 0.01f;
  std::vector<float> input(a.begin(), a.begin() + model::kModel.input * model::kModel.input);
  for (auto _ : st) {
    const float* in = input.data();
    float* buf[2] = {a.data(), b.data()};
    for (int i = 0; i < model::kModel.n_layers; ++i) {
      const hbeo::LayerDesc& l = model::kLayers[i];
      float* out = buf[i % 2];
      if (l.kind == hbeo::LayerKind::kConv)
        k::conv2d_f32(k::Conv2dShape{l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad}, in,
                      l.weight, l.bias, l.act, out);
      else
        k::fc_f32(l.in_c, l.out_c, in, l.weight, l.bias, l.act, out);
      in = out;
    }
    benchmark::DoNotOptimize(in[0]);
  }
}
BENCHMARK(BM_net_ref)->Name("net/hbeo_ref")->Unit(benchmark::kMicrosecond);

#if defined(HBEO_HAVE_XNNPACK)
void BM_net_xnnpack(benchmark::State& st) {
  std::size_t bytes = hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack);
  if (bytes == 0) {
    st.SkipWithError("runtime built without XNNPACK");
    return;
  }
  // The estimator's own XNNPACK path: begin() minus the adapter/decode/SDF
  // is measured as the difference below; here the operators alone.
  static std::vector<uint8_t> mem(64 << 20);
  static k::XnnArena arena;
  k::xnn_arena_init(&arena, mem.data(), mem.size());
  if (k::xnn_backend_init() != hbeo::Status::kOk) {
    st.SkipWithError("xnn_backend_init failed");
    return;
  }
  std::vector<float> input(std::size_t(model::kModel.input) * model::kModel.input, 0.2f);
  std::vector<float> a(max_act()), b(max_act());
  std::vector<float> scratch(200000);
  std::vector<k::XnnOp> ops(std::size_t(model::kModel.n_layers));
  const float* in = input.data();
  float* buf[2] = {a.data(), b.data()};
  for (int i = 0; i < model::kModel.n_layers; ++i) {
    const hbeo::LayerDesc& l = model::kLayers[i];
    k::XnnLayer x;
    if (l.kind == hbeo::LayerKind::kConv) {
      x.kind = k::XnnOpKind::kConv2d;
      x.conv = k::Conv2dShape{l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad};
    } else {
      x.kind = k::XnnOpKind::kFullyConnected;
      x.fc_in = l.in_c;
      x.fc_out = l.out_c;
    }
    x.weight = l.weight;
    x.bias = l.bias;
    x.act = l.act;
    if (k::xnn_op_create(&arena, x, scratch.data(), scratch.size(), &ops[i]) != hbeo::Status::kOk ||
        k::xnn_op_setup(&ops[i], in, buf[i % 2]) != hbeo::Status::kOk) {
      st.SkipWithError("xnn op create/setup failed");
      return;
    }
    in = buf[i % 2];
  }
  for (auto _ : st) {
    for (auto& op : ops) k::xnn_op_run(&op);
    benchmark::DoNotOptimize(in[0]);
  }
  for (auto& op : ops) k::xnn_op_destroy(&op);
  k::xnn_arena_reset(&arena);
}
BENCHMARK(BM_net_xnnpack)->Name("net/xnnpack")->Unit(benchmark::kMicrosecond);
#endif

// The raycaster a step runs, on a voxelised car-like solid (body box plus
// cabin box, 32^3) at 64 random rotations, 64x64 crops: the dispatched path
// and, as /ref, the scalar walker it must equal bit for bit (same run, so
// the speed-up is a ratio).
const k::VoxelGrid& car32() {
  static k::VoxelGrid grid;
  static bool built = false;
  if (!built) {
    const int g = 32;
    std::vector<uint8_t> occ(std::size_t(g) * g * g, 0);
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x) {
          const float px = (x + 0.5f) / g - 0.5f, py = (y + 0.5f) / g - 0.5f, pz = (z + 0.5f) / g - 0.5f;
          const bool body = px >= -0.5f && px <= 0.5f && py >= -0.2f && py <= 0.02f && pz >= -0.22f && pz <= 0.22f;
          const bool cabin = px >= -0.3f && px <= 0.15f && py > 0.02f && py <= 0.2f && pz >= -0.19f && pz <= 0.19f;
          occ[(std::size_t(z) * g + y) * g + x] = body || cabin;
        }
    k::voxel_grid_build_u8(occ.data(), g, &grid);
    built = true;
  }
  return grid;
}

struct Rotations {
  static constexpr int kN = 64;
  float R[kN][9];
  Rotations() {  // unit quaternions from a fixed LCG, float ops only
    uint32_t s = 5;
    auto u = [&s] {
      s = s * 1664525u + 1013904223u;
      return float(s >> 8) / 16777216.0f * 2.0f - 1.0f;
    };
    for (auto& M : R) {
      float q[4], n = 0;
      do {
        n = 0;
        for (float& v : q) { v = u(); n += v * v; }
      } while (n > 1.0f || n < 1e-3f);
      const float r = 1.0f / __builtin_sqrtf(n);
      const float w = q[0] * r, x = q[1] * r, y = q[2] * r, z = q[3] * r;
      const float m[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                          2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                          2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
      std::memcpy(M, m, sizeof m);
    }
  }
};

enum class Cast { kOrtho, kOrthoSil, kPinholeFitted, kPinhole };

void BM_raycast(benchmark::State& st, Cast cast, bool ref) {
  const k::VoxelGrid& grid = car32();
  static Rotations rots;
  static float depth[64 * 64];
  static uint8_t sil[64 * 64];
  const k::PinholeCrop crop{1.5f, 1.6f, 0.9f};  // a car about 1.5 m away
  k::OrthoFit fit;
  int i = 0;
  for (auto _ : st) {
    const float* R = rots.R[i++ % Rotations::kN];
    switch (cast) {
      case Cast::kOrtho:
        (ref ? k::raycast_ortho_fitted_scalar : k::raycast_ortho_fitted)(grid, R, 64, 0.1f, depth, sil, &fit);
        break;
      case Cast::kOrthoSil:
        (ref ? k::raycast_ortho_fitted_scalar : k::raycast_ortho_fitted)(grid, R, 64, 0.1f, nullptr, sil, &fit);
        break;
      case Cast::kPinholeFitted:
        (ref ? k::raycast_pinhole_fitted_scalar : k::raycast_pinhole_fitted)(grid, R, 64, 0.1f, crop, depth,
                                                                             sil, &fit);
        break;
      case Cast::kPinhole: {  // a full 64x64 perspective render, the object filling the view
        const float t[3] = {0.f, 0.f, 1.5f};
        const k::Intrinsics K{64.f, 64.f, 32.f, 32.f};
        (ref ? k::raycast_pinhole_scalar : k::raycast_pinhole)(grid, R, t, 1.0f, K, 64, 64, depth, sil);
        break;
      }
    }
    benchmark::DoNotOptimize(sil);
    benchmark::ClobberMemory();
  }
}
BENCHMARK_CAPTURE(BM_raycast, ortho, Cast::kOrtho, false)->Name("raycast/ortho/32to64")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, ortho_ref, Cast::kOrtho, true)
    ->Name("raycast/ortho/32to64/ref")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, ortho_sil, Cast::kOrthoSil, false)
    ->Name("raycast/ortho_sil/32to64")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, ortho_sil_ref, Cast::kOrthoSil, true)
    ->Name("raycast/ortho_sil/32to64/ref")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, pinhole_fitted, Cast::kPinholeFitted, false)
    ->Name("raycast/pinhole_fitted/32to64")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, pinhole_fitted_ref, Cast::kPinholeFitted, true)
    ->Name("raycast/pinhole_fitted/32to64/ref")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, pinhole, Cast::kPinhole, false)
    ->Name("raycast/pinhole/32to64")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_raycast, pinhole_ref, Cast::kPinhole, true)
    ->Name("raycast/pinhole/32to64/ref")->Unit(benchmark::kMicrosecond);

void BM_step_posterior(benchmark::State& st, bool perspective, bool depth_residual) {
  static hbeo::Estimator est;
  hbeo::Options o = hbeo::Options::paper();
  o.perspective = perspective;  // the frames come from a pinhole camera
  o.depth_residual = depth_residual;
  if (!frames().ok || est.init(g_arena, sizeof g_arena, &model::kModel, o) != hbeo::Status::kOk ||
      est.begin(frames().view[1], 1, 1 << 30) != hbeo::Status::kOk) {
    st.SkipWithError("setup failed");
    return;
  }
  for (auto _ : st) {
    if (est.step() != hbeo::Status::kOk) {
      st.SkipWithError("step failed");
      return;
    }
  }
}
BENCHMARK_CAPTURE(BM_step_posterior, ortho, false, false)->Name("step/posterior")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_step_posterior, perspective, true, false)
    ->Name("step/posterior_perspective")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_step_posterior, depth_residual, false, true)
    ->Name("step/posterior_depth_residual")->Unit(benchmark::kMicrosecond);

// Estimates over the four frames in turn with options o, budget steps (in
// an arena of the options' worker count).
void run_estimates(benchmark::State& st, const hbeo::Options& o, int steps) {
  static hbeo::Estimator est;
  const std::size_t bytes = hbeo::arena_bytes(model::kModel, o.backend, o.workers);
  static std::vector<uint8_t> big;
  uint8_t* arena = g_arena;
  if (bytes > sizeof g_arena) {
    big.assign(bytes + 64, 0);
    arena = big.data() + (64 - reinterpret_cast<std::uintptr_t>(big.data()) % 64) % 64;
  }
  if (!frames().ok || est.init(arena, bytes, &model::kModel, o) != hbeo::Status::kOk) {
    st.SkipWithError("setup failed");
    return;
  }
  hbeo::Result r;
  uint64_t i = 0;
  for (auto _ : st) {
    hbeo::Budget b;
    b.steps = steps;
    if (est.estimate(frames().view[i % 4], b, i, &r) != hbeo::Status::kOk) {
      st.SkipWithError("estimate failed");
      return;
    }
    ++i;
  }
}

void BM_estimate(benchmark::State& st, hbeo::Mode mode, int steps, bool mirror_tta = false) {
  hbeo::Options o = hbeo::Options::paper();
  o.mode = mode;
  o.mirror_tta = mirror_tta;
  run_estimates(st, o, steps);
}
BENCHMARK_CAPTURE(BM_estimate, posterior_N5, hbeo::Mode::kPosterior, 5)
    ->Name("estimate/posterior/N5")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate, posterior_N25, hbeo::Mode::kPosterior, 25)
    ->Name("estimate/posterior/N25")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate, posterior_N100, hbeo::Mode::kPosterior, 100)
    ->Name("estimate/posterior/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate, likelihood_N100, hbeo::Mode::kLikelihood, 100)
    ->Name("estimate/likelihood/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate, posterior_mirror_N100, hbeo::Mode::kPosterior, 100, true)
    ->Name("estimate/posterior_mirror_tta/N100")->Unit(benchmark::kMillisecond);
// The defaults (Options(): mirror, depth residual, shape retrieval from the
// model's library (else completion of the top 8), 24 refinement moves, and
// these pinhole frames rectified), against the paper's posterior above:
// the cost bound of docs/runtime.md is a ratio of the two.
void BM_estimate_default(benchmark::State& st, int steps, bool perspective, int top_k = 0,
                         bool rectify = true, int refine_steps = -1, int retrieval = -1) {
  hbeo::Options o;
  o.perspective = perspective;
  o.rectify = rectify;
  if (top_k > 0) o.top_k = top_k;
  if (refine_steps >= 0) o.refine_steps = refine_steps;
  if (retrieval >= 0) o.retrieval_candidates = retrieval;
  run_estimates(st, o, steps);
}
BENCHMARK_CAPTURE(BM_estimate_default, N5, 5, false)
    ->Name("estimate/default/N5")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate_default, N100, 100, false)
    ->Name("estimate/default/N100")->Unit(benchmark::kMillisecond);
// The defaults with the completion phase re-ranking the top 4 instead of 8:
// the cheaper variant weighed against the cost bound (docs/runtime.md,
// "Choosing a configuration").
BENCHMARK_CAPTURE(BM_estimate_default, top4_N100, 100, false, 4)
    ->Name("estimate/default_top4/N100")->Unit(benchmark::kMillisecond);
// The defaults without the refinement (Options::refine_steps 0): what its
// moves and the completed shape's decode cost.
BENCHMARK_CAPTURE(BM_estimate_default, no_refine_N100, 100, false, 0, true, 0)
    ->Name("estimate/default_no_refine/N100")->Unit(benchmark::kMillisecond);
// ... and with fewer or more moves than the defaults' 24 (8: the defaults
// before; the cost bound's choice, docs/runtime.md "Refinement").
BENCHMARK_CAPTURE(BM_estimate_default, refine8_N100, 100, false, 0, true, 8)
    ->Name("estimate/default_refine8/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate_default, refine16_N100, 100, false, 0, true, 16)
    ->Name("estimate/default_refine16/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate_default, refine32_N100, 100, false, 0, true, 32)
    ->Name("estimate/default_refine32/N100")->Unit(benchmark::kMillisecond);
// The shape retrieval (docs/runtime.md, "Shape retrieval"): the defaults
// without it (the model's library unused: the completion of the top 8
// instead), and trying 3 or 8 exemplars instead of Options()'s.
BENCHMARK_CAPTURE(BM_estimate_default, no_retrieval_N100, 100, false, 0, true, -1, 0)
    ->Name("estimate/default_no_retrieval/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate_default, retrieval3_N100, 100, false, 0, true, -1, 3)
    ->Name("estimate/default_retrieval3/N100")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_estimate_default, retrieval8_N100, 100, false, 0, true, -1, 8)
    ->Name("estimate/default_retrieval8/N100")->Unit(benchmark::kMillisecond);
// The same with the perspective verifier against the pinhole crop (the
// defaults before rectification).
BENCHMARK_CAPTURE(BM_estimate_default, perspective_N100, 100, true)
    ->Name("estimate/default_perspective_verifier/N100")->Unit(benchmark::kMillisecond);
// The same without rectification: the orthographic verifier on the
// adapter's own crop (what the rectified crop costs and saves).
BENCHMARK_CAPTURE(BM_estimate_default, no_rectify_N100, 100, false, 0, false)
    ->Name("estimate/default_no_rectify/N100")->Unit(benchmark::kMillisecond);
// Parallel steps (Options::workers) through a caller's thread pool
// (bench/thread_pool.h): the same result bits as one worker; wall time,
// since the work is spread over threads.
void BM_estimate_workers(benchmark::State& st, bool defaults, int workers) {
  static hbeo::bench::ThreadPool* pool = nullptr;
  if (pool == nullptr || pool->workers() != workers) {
    delete pool;
    pool = new hbeo::bench::ThreadPool(workers);
  }
  hbeo::Options o = defaults ? hbeo::Options() : hbeo::Options::paper();
  o.workers = workers;
  o.parallel_for = &hbeo::bench::ThreadPool::parallel_for;
  o.parallel_ctx = pool;
  run_estimates(st, o, 100);
}
BENCHMARK_CAPTURE(BM_estimate_workers, posterior_N100_w1, false, 1)
    ->Name("estimate/posterior/N100/workers:1")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_estimate_workers, posterior_N100_w2, false, 2)
    ->Name("estimate/posterior/N100/workers:2")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_estimate_workers, default_N100_w1, true, 1)
    ->Name("estimate/default/N100/workers:1")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_estimate_workers, default_N100_w2, true, 2)
    ->Name("estimate/default/N100/workers:2")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_estimate, point, hbeo::Mode::kPointEstimate, 1)
    ->Name("estimate/point")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_estimate, point_mirror, hbeo::Mode::kPointEstimate, 1, true)
    ->Name("estimate/point_mirror_tta")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
