// Network kernels, one thread: our dispatched f32 conv / fc (the bit-exact
// path) side by side with XNNPACK f32 and qs8 on the default network's layers
// (docs/weights-format.md), plus the int8 shape decode at d = 64, 32^3.
// Names: conv/<impl>/<in_h>x<in_w>x<in_c>to<out_c>s<stride>.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "aligned.h"
#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"
#if defined(HBEO_HAVE_XNNPACK)
#include <xnnpack.h>

#include "hbeo/kernels/xnn_backend.h"
#endif

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

const Conv2dShape kLayers[] = {{64, 64, 1, 16, 3, 1, 1},  {64, 64, 16, 32, 3, 2, 1},
                               {32, 32, 32, 64, 3, 2, 1}, {16, 16, 64, 128, 3, 2, 1},
                               {8, 8, 128, 64, 3, 2, 1}};

std::string shape_name(const Conv2dShape& s) {
  return std::to_string(s.in_h) + "x" + std::to_string(s.in_w) + "x" + std::to_string(s.in_c) +
         "to" + std::to_string(s.out_c) + "s" + std::to_string(s.stride);
}

template <class T>
using AVec = hbeo::codegen::AlignedVector<T>;

AVec<float> random_floats(size_t n, uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  AVec<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

struct ConvData {
  AVec<float> in, w, b, out;
  explicit ConvData(const Conv2dShape& s)
      : in(random_floats((size_t)s.in_h * s.in_w * s.in_c, 1, 0, 1)),
        w(random_floats((size_t)s.kernel * s.kernel * s.in_c * s.out_c, 2, -0.2f, 0.2f)),
        b(random_floats(s.out_c, 3, -0.1f, 0.1f)),
        out((size_t)s.out_h() * s.out_w() * s.out_c) {}
};

void set_macs(benchmark::State& st, double macs) {
  st.counters["MAC/s"] = benchmark::Counter(macs, benchmark::Counter::kIsIterationInvariantRate);
}

double conv_macs(const Conv2dShape& s) {
  return double(s.out_h()) * s.out_w() * s.out_c * s.kernel * s.kernel * s.in_c;
}

void bench_conv_hbeo(benchmark::State& st, Conv2dShape s, Isa isa) {
  ConvData d(s);
  if (!isa_force(isa)) {
    st.SkipWithError("isa unavailable");
    return;
  }
  for (auto _ : st) {
    conv2d_f32(s, d.in.data(), d.w.data(), d.b.data(), Act::kRelu, d.out.data());
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  set_macs(st, conv_macs(s));
}

void bench_fc_hbeo(benchmark::State& st, Isa isa) {
  const int in = 1024, out = 256;
  auto x = random_floats(in, 4, -1, 1), w = random_floats((size_t)in * out, 5, -0.1f, 0.1f),
       b = random_floats(out, 6, -0.1f, 0.1f);
  AVec<float> y(out);
  if (!isa_force(isa)) {
    st.SkipWithError("isa unavailable");
    return;
  }
  for (auto _ : st) {
    fc_f32(in, out, x.data(), w.data(), b.data(), Act::kRelu, y.data());
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  set_macs(st, double(in) * out);
}

void bench_decode(benchmark::State& st, Isa isa) {
  const int d = 64, n = 32 * 32 * 32;
  AVec<int8_t> basis((size_t)d * n);
  std::mt19937 rng(7);
  for (auto& v : basis) v = static_cast<int8_t>(int(rng() % 256) - 128);
  auto scale = random_floats(d, 8, 0.001f, 0.01f), coeff = random_floats(d, 9, -1, 1),
       mean = random_floats(n, 10, -1, 1);
  AVec<float> out(n);
  if (!isa_force(isa)) {
    st.SkipWithError("isa unavailable");
    return;
  }
  for (auto _ : st) {
    decode_s8_f32(d, n, basis.data(), scale.data(), mean.data(), coeff.data(), out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  st.SetBytesProcessed(int64_t(st.iterations()) * d * n);
}

#if defined(HBEO_HAVE_XNNPACK)
alignas(64) uint8_t g_arena_mem[32 << 20];
XnnArena g_arena;

void bench_conv_xnn(benchmark::State& st, Conv2dShape s) {
  xnn_arena_reset(&g_arena);  // no operator outlives its benchmark
  ConvData d(s);
  XnnLayer l;
  l.kind = XnnOpKind::kConv2d;
  l.conv = s;
  l.weight = d.w.data();
  l.bias = d.b.data();
  l.act = Act::kRelu;
  std::vector<float> scratch(xnn_layer_scratch_floats(l));
  XnnOp op;
  if (!ok(xnn_op_create(&g_arena, l, scratch.data(), scratch.size(), &op)) ||
      !ok(xnn_op_setup(&op, d.in.data(), d.out.data()))) {
    st.SkipWithError("xnnpack create/setup failed");
    return;
  }
  for (auto _ : st) {
    xnn_op_run(&op);
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  xnn_op_destroy(&op);
  set_macs(st, conv_macs(s));
}

// qs8 peer for the f32-versus-int8 question: per-tensor scales, ReLU clamp.
void bench_conv_xnn_qs8(benchmark::State& st, Conv2dShape s) {
  const size_t n_in = (size_t)s.in_h * s.in_w * s.in_c;
  const size_t n_w = (size_t)s.kernel * s.kernel * s.in_c * s.out_c;
  AVec<int8_t> in(n_in), w(n_w), out((size_t)s.out_h() * s.out_w() * s.out_c);
  std::vector<int32_t> b(s.out_c);
  std::mt19937 rng(11);
  xnn_arena_reset(&g_arena);
  for (auto& v : in) v = static_cast<int8_t>(int(rng() % 256) - 128);
  for (auto& v : w) v = static_cast<int8_t>(int(rng() % 255) - 127);
  for (auto& v : b) v = int32_t(rng() % 2001) - 1000;
  xnn_bind_arena(&g_arena);
  xnn_operator_t op = nullptr;
  // OHWI like the f32 path; the values do not matter for speed.
  if (xnn_create_convolution2d_nhwc_qs8(
          s.pad, s.pad, s.pad, s.pad, s.kernel, s.kernel, s.stride, s.stride, 1, 1, 1, s.in_c,
          s.out_c, s.in_c, s.out_c, -128, 1.0f / 255, 0.2f / 127, w.data(), b.data(), -128,
          0.05f, -128, 127, 0, &op) != xnn_status_success ||
      xnn_setup_convolution2d_nhwc_qs8(op, 1, s.in_h, s.in_w, in.data(), out.data(), nullptr) !=
          xnn_status_success) {
    st.SkipWithError("xnnpack qs8 create/setup failed");
    return;
  }
  for (auto _ : st) {
    xnn_run_operator(op, nullptr);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  xnn_delete_operator(op);
  set_macs(st, conv_macs(s));
}

void bench_fc_xnn(benchmark::State& st) {
  xnn_arena_reset(&g_arena);
  const int in = 1024, out = 256;
  auto x = random_floats(in, 4, -1, 1), w = random_floats((size_t)in * out, 5, -0.1f, 0.1f),
       b = random_floats(out, 6, -0.1f, 0.1f);
  AVec<float> y(out);
  XnnLayer l;
  l.kind = XnnOpKind::kFullyConnected;
  l.fc_in = in;
  l.fc_out = out;
  l.weight = w.data();
  l.bias = b.data();
  l.act = Act::kRelu;
  XnnOp op;
  if (!ok(xnn_op_create(&g_arena, l, nullptr, 0, &op)) ||
      !ok(xnn_op_setup(&op, x.data(), y.data()))) {
    st.SkipWithError("xnnpack create/setup failed");
    return;
  }
  for (auto _ : st) {
    xnn_op_run(&op);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  xnn_op_destroy(&op);
  set_macs(st, double(in) * out);
}
#endif

Isa best_isa() {
  for (Isa i : {Isa::kAvx512, Isa::kAvx2, Isa::kNeon, Isa::kSse2}) {
    if (isa_available(i)) return i;
  }
  return Isa::kScalar;
}

}  // namespace


// ---------------------------------------------------------------------------
// BENCH-ONLY EXPERIMENT, never in the runtime: the runtime's own tile
// template (kernels/src/nn/nn_tile.h, conv2d_simd<V, 6, 2>) instantiated here
// with AVX2 traits whose add(acc, mul(x, w)) is one vfmadd231ps, to show what
// part of the gap between the AVX2 variant and XNNPACK is FMA and what part
// is the kernel's structure or the vector width:
//   conv/exp_avx2_fma/...   NOT bit-exact (one rounding instead of two).
// (The 16-lane AVX-512 mul + add tile, bit-exact, is now the runtime's
// avx512 variant: conv/hbeo/... on a CPU with AVX-512F, conv/hbeo_avx2/...
// beside it.) x86-64 with GCC / Clang only; skipped without FMA.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HBEO_NN_BENCH_EXPERIMENTS 1
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#if !defined(__clang__)
// GCC contracts a * b + c by default in C++: only the fused traits may fuse.
#pragma GCC optimize("fp-contract=off")
#endif
#include <immintrin.h>

#include "../kernels/src/nn/nn_tile.h"

namespace exp_nn {

struct VAvx2FmaExp {
  using reg = __m256;
  static constexpr int kLanes = 8;
  struct prod {
    __m256 a, b;
  };
  static reg zero() { return _mm256_setzero_ps(); }
  static reg set1(float v) { return _mm256_set1_ps(v); }
  static reg loadu(const float* p) { return _mm256_loadu_ps(p); }
  static void storeu(float* p, reg v) { _mm256_storeu_ps(p, v); }
  // mul is deferred so that add(acc, mul(x, w)) becomes one vfmadd.
  static prod mul(reg a, reg b) { return {a, b}; }
  static reg add(reg acc, prod p) { return _mm256_fmadd_ps(p.a, p.b, acc); }
  static reg relu(reg a) { return _mm256_max_ps(a, _mm256_setzero_ps()); }
};

__attribute__((noinline)) void conv_avx2_fma(const Conv2dShape& s, const float* in,
                                             const float* w, const float* b, Act act,
                                             float* out) {
  hbeo::kernels::conv2d_simd<VAvx2FmaExp, 6, 2>(s, in, w, b, act, out);
}

}  // namespace exp_nn
#pragma GCC pop_options

namespace {

using ConvFn = void (*)(const Conv2dShape&, const float*, const float*, const float*, Act,
                        float*);

void bench_conv_exp(benchmark::State& st, Conv2dShape s, ConvFn fn, bool must_match) {
  ConvData d(s);
  std::vector<float> ref(d.out.size());
  conv2d_f32_ref(s, d.in.data(), d.w.data(), d.b.data(), Act::kRelu, ref.data());
  fn(s, d.in.data(), d.w.data(), d.b.data(), Act::kRelu, d.out.data());
  const bool same = std::memcmp(ref.data(), d.out.data(), ref.size() * sizeof(float)) == 0;
  if (must_match && !same) {
    st.SkipWithError("experiment differs from conv2d_f32_ref");
    return;
  }
  for (auto _ : st) {
    fn(s, d.in.data(), d.w.data(), d.b.data(), Act::kRelu, d.out.data());
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  st.counters["bit_exact"] = same ? 1 : 0;
  set_macs(st, conv_macs(s));
}

}  // namespace
#endif  // x86-64 experiments

int main(int argc, char** argv) {
  const Isa best = best_isa();
  // hbeo/ is the dispatched path (best ISA); the other ISAs show what each buys.
  const std::pair<const char*, Isa> impls[] = {
      {"hbeo", best}, {"hbeo_avx2", Isa::kAvx2}, {"hbeo_sse2", Isa::kSse2},
      {"hbeo_scalar", Isa::kScalar}};
#if defined(HBEO_HAVE_XNNPACK)
  xnn_arena_init(&g_arena, g_arena_mem, sizeof(g_arena_mem));
  if (!ok(xnn_backend_init())) std::fprintf(stderr, "xnnpack backend unavailable\n");
#endif
  for (const Conv2dShape& s : kLayers) {
    for (auto& [name, isa] : impls) {
      if (!isa_available(isa) || (isa == best && name != std::string("hbeo"))) continue;
      benchmark::RegisterBenchmark(("conv/" + std::string(name) + "/" + shape_name(s)).c_str(),
                                   bench_conv_hbeo, s, isa);
    }
#if defined(HBEO_HAVE_XNNPACK)
    benchmark::RegisterBenchmark(("conv/xnnpack/" + shape_name(s)).c_str(), bench_conv_xnn, s);
    benchmark::RegisterBenchmark(("conv/xnnpack_qs8/" + shape_name(s)).c_str(),
                                 bench_conv_xnn_qs8, s);
#endif
#if defined(HBEO_NN_BENCH_EXPERIMENTS)
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
      benchmark::RegisterBenchmark(("conv/exp_avx2_fma/" + shape_name(s)).c_str(), bench_conv_exp,
                                   s, exp_nn::conv_avx2_fma, false);
    }
#endif
  }
  for (auto& [name, isa] : impls) {
    if (!isa_available(isa)) continue;
    benchmark::RegisterBenchmark(("fc/" + std::string(name) + "/1024to256").c_str(),
                                 bench_fc_hbeo, isa);
  }
#if defined(HBEO_HAVE_XNNPACK)
  benchmark::RegisterBenchmark("fc/xnnpack/1024to256", bench_fc_xnn);
#endif
  benchmark::RegisterBenchmark("decode/32", bench_decode, best);
  benchmark::RegisterBenchmark("decode_sse2/32", bench_decode, Isa::kSse2);
  benchmark::RegisterBenchmark("decode_scalar/32", bench_decode, Isa::kScalar);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
