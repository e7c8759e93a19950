// Shape-completion benchmarks (Options::completion, complete.h), one
// thread, on the generated default model and the committed sample frames:
// the top 8 of a default N = 100 estimate of each of the four frames, in the
// estimator's completion order, so one iteration is 32 candidates and the
// reported counter per_candidate_us is the time of one.
//   completion/render_align   raycast_ortho_fitted + complete_align
//   completion/label          complete_label
//   completion/solve_next     complete_solve_next along each frame's chain
//   completion/candidate      completion_residual (all of the above)
// and the same phases through the scalar references (complete_label_ref,
// complete_solve_next_ref: the code before the dispatched kernels), /ref.
// Setup checks that completion_residual gives the estimator's residual bits.
#include <benchmark/benchmark.h>

#include <cstring>
#include <string>
#include <vector>

#include "default_model.h"
#include "frame.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/so3.h"
#include "hbeo/pipeline.h"

namespace {

namespace model = hbeo::models::default_model;
namespace k = hbeo::kernels;

constexpr int kFrames = 4;
constexpr int kTop = 8;  // Options()'s top k

alignas(64) uint8_t g_arena[model::kArenaBytes];

struct FrameData {
  std::vector<float> crop_depth;
  std::vector<uint8_t> crop_mask, classes;
  std::vector<float> prior;
  k::VoxelGrid shape{};
  float R[kTop][9];
  // Per candidate, filled by setup: the alignment and the labels.
  k::CompleteAlign align[kTop];
  std::vector<uint8_t> n_occ[kTop], n_free[kTop];
  k::CompleteLabels lab[kTop];
};

struct Setup {
  FrameData f[kFrames];
  k::CompleteGram gram{};
  hbeo::Completion comp{};
  // Work buffers (as the arena's).
  std::vector<uint8_t> sil, labels;
  std::vector<float> depth, align_scratch, sums, work;
  bool ok = true;
  std::string why;

  Setup() { build(); }
  void build() {
    const auto& m = model::kModel;
    const char* names[] = {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25",
                           "sofa_az300_el15"};
    const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
    const int px = m.input * m.input;
    const int gc = m.grid / 2;
    const std::size_t nb = std::size_t(gc) * gc * gc;
    sil.resize(std::size_t(px));
    depth.resize(std::size_t(px));
    align_scratch.resize(std::size_t(px));
    labels.resize(4 * nb);
    sums.resize(k::complete_state_floats(m.shape_dim));
    work.resize(k::complete_work_floats(m.shape_dim));
    const k::CompleteModel cm{m.grid, m.shape_dim, m.basis, m.basis_scale, m.shape_mean};
    std::vector<double> gs(k::complete_gram_scratch_bytes() / sizeof(double));
    if (!hbeo::ok(k::complete_gram(cm, &gram, gs.data()))) return fail("gram");
    hbeo::Options with;  // the defaults: completion of the top 8
    if (!with.completion || with.top_k != kTop) return fail("defaults changed");
    if (!hbeo::ok(hbeo::compose_completion(with, m, &comp, nullptr))) return fail("compose");
    hbeo::Options without = with;
    without.completion = false;
    for (int i = 0; i < kFrames; ++i) {
      std::vector<uint16_t> d(cap);
      std::vector<uint8_t> mk(cap);
      hbeo::demo::FrameHeader h;
      const std::string p = std::string(HBEO_FRAMES_DIR) + "/" + names[i] + ".hbf";
      if (!hbeo::demo::read_frame(p.c_str(), &h, d.data(), mk.data(), cap)) return fail("frame");
      const hbeo::View view = hbeo::demo::frame_view(h, d.data(), mk.data());
      hbeo::Result rw, ro;
      {
        hbeo::Estimator e;
        if (!hbeo::ok(e.init(g_arena, sizeof g_arena, &m, with)) ||
            !hbeo::ok(e.estimate(view, hbeo::Budget{100}, 1, &rw)))
          return fail("estimate with completion");
      }
      hbeo::Estimator e;
      if (!hbeo::ok(e.init(g_arena, sizeof g_arena, &m, without)) ||
          !hbeo::ok(e.estimate(view, hbeo::Budget{100}, 1, &ro)) || ro.n_top != kTop)
        return fail("estimate");
      FrameData& F = f[i];
      const hbeo::FrameState& fs = e.frame();
      F.crop_depth.assign(fs.crop_depth, fs.crop_depth + px);
      F.crop_mask.assign(fs.crop_mask, fs.crop_mask + px);
      F.prior.assign(fs.head, fs.head + m.shape_dim);
      F.shape = *fs.shape;
      F.classes.resize(std::size_t(px));
      k::complete_pixel_classes(F.crop_mask.data(), m.input, F.classes.data());
      int order[kTop];
      hbeo::completion_order(ro.top, kTop, order);
      hbeo::CompletionInput in = input(F);
      for (int c = 0; c < kTop; ++c) {
        const hbeo::Candidate& cand = ro.top[order[c]];
        k::so3_exp(cand.r_crop, F.R[c]);
        const float res = hbeo::completion_residual(comp, in, F.R[c]);
        float want = -2.0f;
        for (int j = 0; j < rw.n_top; ++j)
          if (rw.top[j].step == cand.step) want = rw.top[j].completion;
        if (std::memcmp(&res, &want, sizeof res) != 0) return fail("residual bits differ");
        // The alignment and labels, kept for the phase benchmarks.
        k::OrthoFit fit{};
        if (!hbeo::ok(k::raycast_ortho_fitted(F.shape, F.R[c], m.input, m.adapter_margin,
                                           depth.data(), sil.data(), &fit)) ||
            !hbeo::ok(k::complete_align(F.crop_depth.data(), F.crop_mask.data(), sil.data(),
                                     depth.data(), m.input, fit, align_scratch.data(),
                                     &F.align[c])))
          return fail("align");
        F.n_occ[c].resize(nb);
        F.n_free[c].resize(nb);
        F.lab[c].n_occ = F.n_occ[c].data();
        F.lab[c].n_free = F.n_free[c].data();
        if (!hbeo::ok(k::complete_label(F.crop_depth.data(), F.classes.data(), m.input, m.grid,
                                     F.R[c], F.align[c], &F.lab[c])))
          return fail("label");
      }
    }
  }
  void fail(const char* w) {
    ok = false;
    why = w;
  }
  k::CompleteState state() {
    const int gc = model::kModel.grid / 2;
    const std::size_t nb = std::size_t(gc) * gc * gc;
    return k::CompleteState{sums.data(), labels.data() + 2 * nb, labels.data() + 3 * nb, false};
  }
  k::CompleteState st_{};
  hbeo::CompletionInput input(FrameData& F) {
    const auto& m = model::kModel;
    const int gc = m.grid / 2;
    const std::size_t nb = std::size_t(gc) * gc * gc;
    st_ = state();
    hbeo::CompletionInput in;
    in.size = m.input;
    in.in_depth = F.crop_depth.data();
    in.in_mask = F.crop_mask.data();
    in.classes = F.classes.data();
    in.shape = &F.shape;
    in.margin = m.adapter_margin;
    in.model = &m;
    in.gram = &gram;
    in.prior = F.prior.data();
    in.silhouette = sil.data();
    in.depth = depth.data();
    in.align_scratch = align_scratch.data();
    in.n_occ = labels.data();
    in.n_free = labels.data() + nb;
    in.solve_scratch = work.data();
    in.solve_floats = work.size();
    in.state = &st_;
    return in;
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

bool ready(benchmark::State& st) {
  if (!setup().ok) {
    st.SkipWithError(setup().why.c_str());
    return false;
  }
  return true;
}

void per_candidate(benchmark::State& st) {
  st.counters["per_candidate_us"] = benchmark::Counter(
      double(st.iterations()) * kFrames * kTop * 1e-6,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_render_align(benchmark::State& st) {
  if (!ready(st)) return;
  Setup& S = setup();
  const auto& m = model::kModel;
  for (auto _ : st)
    for (FrameData& F : S.f)
      for (int c = 0; c < kTop; ++c) {
        k::OrthoFit fit{};
        k::CompleteAlign a{};
        k::raycast_ortho_fitted(F.shape, F.R[c], m.input, m.adapter_margin, S.depth.data(),
                                S.sil.data(), &fit);
        k::complete_align(F.crop_depth.data(), F.crop_mask.data(), S.sil.data(), S.depth.data(),
                          m.input, fit, S.align_scratch.data(), &a);
        benchmark::DoNotOptimize(a);
      }
  per_candidate(st);
}
BENCHMARK(BM_render_align)->Name("completion/render_align")->Unit(benchmark::kMicrosecond);

void BM_label(benchmark::State& st, bool ref) {
  if (!ready(st)) return;
  Setup& S = setup();
  const auto& m = model::kModel;
  const std::size_t nb = S.labels.size() / 4;
  for (auto _ : st)
    for (FrameData& F : S.f)
      for (int c = 0; c < kTop; ++c) {
        k::CompleteLabels lab;
        lab.n_occ = S.labels.data();
        lab.n_free = S.labels.data() + nb;
        if (ref)
          k::complete_label_ref(F.crop_depth.data(), F.classes.data(), m.input, m.grid, F.R[c],
                                F.align[c], &lab);
        else
          k::complete_label(F.crop_depth.data(), F.classes.data(), m.input, m.grid, F.R[c],
                            F.align[c], &lab, S.align_scratch.data());
        benchmark::DoNotOptimize(lab.occupied);
      }
  per_candidate(st);
}
BENCHMARK_CAPTURE(BM_label, fast, false)->Name("completion/label")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_label, ref, true)->Name("completion/label/ref")->Unit(benchmark::kMicrosecond);

void BM_solve_next(benchmark::State& st, bool ref) {
  if (!ready(st)) return;
  Setup& S = setup();
  const auto& m = model::kModel;
  const k::CompleteModel cm{m.grid, m.shape_dim, m.basis, m.basis_scale, m.shape_mean};
  for (auto _ : st)
    for (FrameData& F : S.f) {
      k::CompleteState state = S.state();
      for (int c = 0; c < kTop; ++c) {
        k::CompleteFit fit;
        auto solve = ref ? k::complete_solve_next_ref : k::complete_solve_next;
        solve(cm, S.gram, F.lab[c], F.prior.data(), S.comp.lambda, &state, S.work.data(),
              S.work.size(), nullptr, &fit);
        benchmark::DoNotOptimize(fit.residual);
      }
    }
  per_candidate(st);
}
BENCHMARK_CAPTURE(BM_solve_next, fast, false)
    ->Name("completion/solve_next")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_solve_next, ref, true)
    ->Name("completion/solve_next/ref")->Unit(benchmark::kMicrosecond);

void BM_candidate(benchmark::State& st) {
  if (!ready(st)) return;
  Setup& S = setup();
  for (auto _ : st)
    for (FrameData& F : S.f) {
      hbeo::CompletionInput in = S.input(F);
      for (int c = 0; c < kTop; ++c) {
        const float r = hbeo::completion_residual(S.comp, in, F.R[c]);
        benchmark::DoNotOptimize(r);
      }
    }
  per_candidate(st);
}
BENCHMARK(BM_candidate)->Name("completion/candidate")->Unit(benchmark::kMicrosecond);

// completion_residual's steps through the references.
void BM_candidate_ref(benchmark::State& st) {
  if (!ready(st)) return;
  Setup& S = setup();
  const auto& m = model::kModel;
  const k::CompleteModel cm{m.grid, m.shape_dim, m.basis, m.basis_scale, m.shape_mean};
  const std::size_t nb = S.labels.size() / 4;
  for (auto _ : st)
    for (FrameData& F : S.f) {
      k::CompleteState state = S.state();
      for (int c = 0; c < kTop; ++c) {
        k::OrthoFit fit{};
        k::CompleteAlign a{};
        k::raycast_ortho_fitted(F.shape, F.R[c], m.input, m.adapter_margin, S.depth.data(),
                                S.sil.data(), &fit);
        k::complete_align(F.crop_depth.data(), F.crop_mask.data(), S.sil.data(), S.depth.data(),
                          m.input, fit, S.align_scratch.data(), &a);
        k::CompleteLabels lab;
        lab.n_occ = S.labels.data();
        lab.n_free = S.labels.data() + nb;
        k::complete_label_ref(F.crop_depth.data(), F.classes.data(), m.input, m.grid, F.R[c], a,
                              &lab);
        k::CompleteFit f;
        k::complete_solve_next_ref(cm, S.gram, lab, F.prior.data(), S.comp.lambda, &state,
                                   S.work.data(), S.work.size(), nullptr, &f);
        benchmark::DoNotOptimize(f.residual);
      }
    }
  per_candidate(st);
}
BENCHMARK(BM_candidate_ref)->Name("completion/candidate/ref")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
