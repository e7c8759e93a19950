// What a bigger model costs: one anytime step and a whole N = 100 estimate
// (the paper's posterior, Options::paper(), and the defaults, Options())
// against the shape grid (32^3, 64^3) and the crop (64, 128), on the
// committed frames. The models are codegen's random ones (the default
// network's trunk, seeded weights, a mean that decodes to a solid ellipsoid),
// so the raycast walks a real solid; their answers mean nothing, their cost
// is the point (docs/runtime.md, "Scaling").
//   scaling/step/g<G>/crop<C>, scaling/estimate/g<G>/crop<C>/N100[/default]
#include <benchmark/benchmark.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_frames.h"
#include "codegen.h"
#include "hbeo/estimator.h"

namespace {

using hbeo::bench::frames;

struct Sized {
  hbeo::codegen::LoadedModel lm;
  std::vector<uint8_t> raw;
  uint8_t* arena = nullptr;
  std::size_t bytes = 0;
};

// One random model per (grid, crop), with an arena for it.
Sized* model_for(int grid, int crop) {
  static std::map<std::pair<int, int>, std::unique_ptr<Sized>> cache;
  auto& slot = cache[{grid, crop}];
  if (!slot) {
    auto s = std::make_unique<Sized>();
    hbeo::codegen::RandomModelOptions o;
    o.grid = grid;
    o.input = crop;
    o.classes = {"car", "airplane", "sofa", "chair", "table", "bed"};
    std::string err;
    if (!hbeo::codegen::load_model(hbeo::codegen::make_random_model(o), "scaling", &s->lm, &err))
      return nullptr;
    s->bytes = hbeo::arena_bytes(s->lm.desc);
    s->raw.assign(s->bytes + 64, 0);
    s->arena = s->raw.data() + (64 - reinterpret_cast<std::uintptr_t>(s->raw.data()) % 64) % 64;
    slot = std::move(s);
  }
  return slot.get();
}

void BM_scaling_step(benchmark::State& st, int grid, int crop) {
  Sized* s = model_for(grid, crop);
  static hbeo::Estimator est;
  if (s == nullptr || !frames().ok ||
      est.init(s->arena, s->bytes, &s->lm.desc, hbeo::Options::paper()) != hbeo::Status::kOk ||
      est.begin(frames().view[1], 1, 1 << 30) != hbeo::Status::kOk) {
    st.SkipWithError("setup failed");
    return;
  }
  for (auto _ : st)
    if (est.step() != hbeo::Status::kOk) {
      st.SkipWithError("step failed");
      return;
    }
  st.counters["arena_KiB"] = double(s->bytes) / 1024.0;
}

void BM_scaling_estimate(benchmark::State& st, int grid, int crop, bool defaults) {
  Sized* s = model_for(grid, crop);
  static hbeo::Estimator est;
  const hbeo::Options o = defaults ? hbeo::Options() : hbeo::Options::paper();
  if (s == nullptr || !frames().ok || est.init(s->arena, s->bytes, &s->lm.desc, o) != hbeo::Status::kOk) {
    st.SkipWithError("setup failed");
    return;
  }
  hbeo::Result r;
  uint64_t i = 0;
  for (auto _ : st) {
    // kNoCandidate is a possible answer of a random model; the work is done.
    const hbeo::Status e = est.estimate(frames().view[i % 4], hbeo::Budget{100}, i, &r);
    if (e != hbeo::Status::kOk && e != hbeo::Status::kNoCandidate) {
      st.SkipWithError("estimate failed");
      return;
    }
    ++i;
  }
}

#define HBEO_SCALING(G, C)                                                                     \
  BENCHMARK_CAPTURE(BM_scaling_step, g##G##_crop##C, G, C)                                     \
      ->Name("scaling/step/g" #G "/crop" #C)->Unit(benchmark::kMicrosecond);                   \
  BENCHMARK_CAPTURE(BM_scaling_estimate, g##G##_crop##C, G, C, false)                          \
      ->Name("scaling/estimate/g" #G "/crop" #C "/N100")->Unit(benchmark::kMillisecond);       \
  BENCHMARK_CAPTURE(BM_scaling_estimate, g##G##_crop##C##_default, G, C, true)                 \
      ->Name("scaling/estimate/g" #G "/crop" #C "/N100/default")->Unit(benchmark::kMillisecond);

HBEO_SCALING(32, 64)
HBEO_SCALING(64, 64)
HBEO_SCALING(32, 128)
HBEO_SCALING(64, 128)

}  // namespace

BENCHMARK_MAIN();
