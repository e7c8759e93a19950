// XNNPACK backend against the reference kernels (nn.h): relative tolerance
// over random conv / fc shapes and the default network's layers, arena
// accounting, and zero heap calls while operators run.
//
// Tolerance: XNNPACK sums with FMA in its own order, so each output may
// differ from the reference by up to about 2 n u sum|terms| (both sides' forward
// error bounds); we require |xnn - ref| <= 4 (n + 2) 2^-24 sum|terms| + 1e-6.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/xnn_backend.h"

// malloc interposer: forwards to glibc and counts calls while armed.
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
void* __libc_memalign(size_t, size_t);
}
static std::atomic<long> g_heap_calls{0};
static std::atomic<bool> g_counting{false};
static inline void count_call() {
  if (g_counting.load(std::memory_order_relaxed)) g_heap_calls.fetch_add(1);
}
extern "C" {
void* malloc(size_t n) { count_call(); return __libc_malloc(n); }
void* calloc(size_t a, size_t b) { count_call(); return __libc_calloc(a, b); }
void* realloc(void* p, size_t n) { count_call(); return __libc_realloc(p, n); }
void free(void* p) { if (p != nullptr) count_call(); __libc_free(p); }
void* memalign(size_t a, size_t n) { count_call(); return __libc_memalign(a, n); }
void* aligned_alloc(size_t a, size_t n) { count_call(); return __libc_memalign(a, n); }
int posix_memalign(void** out, size_t a, size_t n) {
  count_call();
  *out = __libc_memalign(a, n);
  return *out != nullptr ? 0 : 12;
}
}

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

alignas(64) uint8_t g_arena_mem[16 << 20];

void fill(std::mt19937& rng, std::vector<float>& v, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  for (float& x : v) x = u(rng);
}

// |terms| sums of the reference, for the tolerance.
void conv_mag(const Conv2dShape& s, const std::vector<float>& in,
              const std::vector<float>& w, const std::vector<float>& b,
              std::vector<double>& mag) {
  mag.assign((size_t)s.out_h() * s.out_w() * s.out_c, 0.0);
  for (int oy = 0; oy < s.out_h(); ++oy)
    for (int ox = 0; ox < s.out_w(); ++ox)
      for (int co = 0; co < s.out_c; ++co) {
        double m = std::fabs(b[co]);
        for (int ky = 0; ky < s.kernel; ++ky)
          for (int kx = 0; kx < s.kernel; ++kx) {
            const int iy = oy * s.stride + ky - s.pad, ix = ox * s.stride + kx - s.pad;
            if (iy < 0 || iy >= s.in_h || ix < 0 || ix >= s.in_w) continue;
            for (int ci = 0; ci < s.in_c; ++ci)
              m += std::fabs(double(in[((size_t)iy * s.in_w + ix) * s.in_c + ci]) *
                             w[((size_t)(ky * s.kernel + kx) * s.in_c + ci) * s.out_c + co]);
          }
        mag[((size_t)oy * s.out_w() + ox) * s.out_c + co] = m;
      }
}

double tol(double n_terms, double mag) { return 4.0 * (n_terms + 2) * 0x1p-24 * mag + 1e-6; }

Status run_conv(XnnArena* arena, const Conv2dShape& s, const std::vector<float>& in,
                const std::vector<float>& w, const std::vector<float>& b, Act act,
                std::vector<float>& out) {
  XnnLayer l;
  l.kind = XnnOpKind::kConv2d;
  l.conv = s;
  l.weight = w.data();
  l.bias = b.data();
  l.act = act;
  std::vector<float> scratch(xnn_layer_scratch_floats(l));
  XnnOp op;
  Status st = xnn_op_create(arena, l, scratch.data(), scratch.size(), &op);
  if (!ok(st)) return st;
  out.assign(xnn_layer_output_floats(l), 0.0f);
  st = xnn_op_setup(&op, in.data(), out.data());
  if (ok(st)) st = xnn_op_run(&op);
  xnn_op_destroy(&op);
  return st;
}

}  // namespace

TEST_CASE("xnnpack: backend initialises and routes allocations to the arena", "[xnnpack]") {
  REQUIRE(ok(xnn_backend_init()));
  REQUIRE(ok(xnn_backend_init()));  // idempotent
  XnnArena a;
  xnn_arena_init(&a, g_arena_mem, sizeof(g_arena_mem));
  std::vector<float> w(9 * 3 * 5, 0.5f), b(5, 0.0f), in(7 * 7 * 3, 1.0f), out;
  REQUIRE(ok(run_conv(&a, {7, 7, 3, 5, 3, 1, 1}, in, w, b, Act::kNone, out)));
  CHECK(a.calls >= 2);
  CHECK(xnn_arena_used_bytes(a) > 9 * 3 * 5 * sizeof(float));
  CHECK(a.failures == 0);
  // A too-small arena fails cleanly with kScratchTooSmall, never crashes.
  alignas(64) static uint8_t tiny[256];
  XnnArena t;
  xnn_arena_init(&t, tiny, sizeof(tiny));
  CHECK(run_conv(&t, {7, 7, 3, 5, 3, 1, 1}, in, w, b, Act::kNone, out) == Status::kScratchTooSmall);
  CHECK(t.used <= sizeof(tiny));
  // Bad arguments.
  XnnLayer bad;
  bad.kind = XnnOpKind::kConv2d;
  bad.conv = {2, 2, 1, 1, 5, 2, 0};
  bad.weight = w.data();
  XnnOp op;
  CHECK_FALSE(ok(xnn_op_create(&a, bad, nullptr, 0, &op)));
  CHECK(xnn_op_run(&op) == Status::kNotReady);
  bad.conv = {7, 7, 3, 5, 3, 1, 1};
  CHECK(xnn_op_create(&a, bad, w.data(), 3, &op) == Status::kScratchTooSmall);
}

TEST_CASE("xnnpack: conv within tolerance of the reference over random shapes", "[xnnpack]") {
  REQUIRE(ok(xnn_backend_init()));
  XnnArena arena;
  std::mt19937 rng(31);
  const int ks[] = {1, 3, 5};
  int done = 0;
  double worst = 0;  // largest |diff| / tolerance seen
  while (done < 1000) {
    Conv2dShape s{};
    s.kernel = ks[rng() % 3];
    s.stride = 1 + int(rng() % 2);
    s.pad = s.kernel == 1 ? 0 : int(rng() % 2);
    s.in_h = 1 + int(rng() % 12);
    s.in_w = 1 + int(rng() % 12);
    s.in_c = 1 + int(rng() % (rng() % 4 == 0 ? 33 : 9));
    s.out_c = 1 + int(rng() % (rng() % 3 == 0 ? 41 : 17));
    if (!ok(conv2d_f32_validate(s))) continue;
    const Act act = rng() % 2 ? Act::kRelu : Act::kNone;
    std::vector<float> in((size_t)s.in_h * s.in_w * s.in_c), w((size_t)s.kernel * s.kernel * s.in_c * s.out_c),
        b(s.out_c), ref((size_t)s.out_h() * s.out_w() * s.out_c), got;
    fill(rng, in, -1, 1);
    fill(rng, w, -1, 1);
    fill(rng, b, -1, 1);
    conv2d_f32_ref(s, in.data(), w.data(), b.data(), act, ref.data());
    xnn_arena_init(&arena, g_arena_mem, sizeof(g_arena_mem));
    REQUIRE(ok(run_conv(&arena, s, in, w, b, act, got)));
    std::vector<double> mag;
    conv_mag(s, in, w, b, mag);
    const double n = double(s.kernel) * s.kernel * s.in_c + 1;
    for (size_t i = 0; i < ref.size(); ++i) {
      const double t = tol(n, mag[i]);
      INFO("case " << done << " i " << i << " ref " << ref[i] << " xnn " << got[i]);
      REQUIRE(std::fabs(double(got[i]) - ref[i]) <= t);
      worst = std::max(worst, std::fabs(double(got[i]) - ref[i]) / t);
    }
    ++done;
  }
  WARN("conv: worst |xnn - ref| / tolerance = " << worst);
}

TEST_CASE("xnnpack: fc within tolerance over random shapes", "[xnnpack]") {
  REQUIRE(ok(xnn_backend_init()));
  XnnArena arena;
  std::mt19937 rng(41);
  for (int t = 0; t < 1000; ++t) {
    const int in = 1 + int(rng() % 300), out = 1 + int(rng() % 70);
    const Act act = rng() % 2 ? Act::kRelu : Act::kNone;
    std::vector<float> x(in), w((size_t)in * out), b(out), ref(out), got(out);
    fill(rng, x, -1, 1);
    fill(rng, w, -1, 1);
    fill(rng, b, -1, 1);
    fc_f32_ref(in, out, x.data(), w.data(), b.data(), act, ref.data());
    xnn_arena_init(&arena, g_arena_mem, sizeof(g_arena_mem));
    XnnLayer l;
    l.kind = XnnOpKind::kFullyConnected;
    l.fc_in = in;
    l.fc_out = out;
    l.weight = w.data();
    l.bias = b.data();
    l.act = act;
    REQUIRE(xnn_layer_scratch_floats(l) == 0);
    XnnOp op;
    REQUIRE(ok(xnn_op_create(&arena, l, nullptr, 0, &op)));
    REQUIRE(ok(xnn_op_setup(&op, x.data(), got.data())));
    REQUIRE(ok(xnn_op_run(&op)));
    xnn_op_destroy(&op);
    for (int o = 0; o < out; ++o) {
      double mag = std::fabs(b[o]);
      for (int i = 0; i < in; ++i) mag += std::fabs(double(x[i]) * w[(size_t)i * out + o]);
      REQUIRE(std::fabs(double(got[o]) - ref[o]) <= tol(in + 1, mag));
    }
  }
}

TEST_CASE("xnnpack: default network, tolerance, arena bytes, zero heap calls in run", "[xnnpack]") {
  REQUIRE(ok(xnn_backend_init()));
  // docs/weights-format.md, hbeo-cnn-v1 with C = 4 and the MDN head.
  const Conv2dShape convs[] = {{64, 64, 1, 16, 3, 1, 1},  {64, 64, 16, 32, 3, 2, 1},
                               {32, 32, 32, 64, 3, 2, 1}, {16, 16, 64, 128, 3, 2, 1},
                               {8, 8, 128, 64, 3, 2, 1}};
  std::mt19937 rng(51);
  std::vector<XnnLayer> layers;
  std::vector<std::vector<float>> ws, bs;
  for (const Conv2dShape& s : convs) {
    ws.emplace_back((size_t)9 * s.in_c * s.out_c);
    bs.emplace_back(s.out_c);
    // He-like scale keeps activations O(1) through the stack.
    const float a = std::sqrt(6.0f / (9.0f * s.in_c));
    fill(rng, ws.back(), -a, a);
    fill(rng, bs.back(), -0.1f, 0.1f);
    XnnLayer l;
    l.kind = XnnOpKind::kConv2d;
    l.conv = s;
    l.act = Act::kRelu;
    layers.push_back(l);
  }
  const int fcs[2][2] = {{1024, 256}, {256, 103}};
  for (auto& f : fcs) {
    ws.emplace_back((size_t)f[0] * f[1]);
    bs.emplace_back(f[1]);
    const float a = std::sqrt(6.0f / f[0]);
    fill(rng, ws.back(), -a, a);
    fill(rng, bs.back(), -0.1f, 0.1f);
    XnnLayer l;
    l.kind = XnnOpKind::kFullyConnected;
    l.fc_in = f[0];
    l.fc_out = f[1];
    l.act = layers.size() == 5 ? Act::kRelu : Act::kNone;
    layers.push_back(l);
  }
  size_t scratch_n = 0;
  for (size_t i = 0; i < layers.size(); ++i) {
    layers[i].weight = ws[i].data();
    layers[i].bias = bs[i].data();
    scratch_n = std::max(scratch_n, xnn_layer_scratch_floats(layers[i]));
  }
  // Ping-pong activations, as an executor would lay them out.
  std::vector<float> input(64 * 64), act_a(64 * 64 * 16), act_b(64 * 64 * 16), scratch(scratch_n);
  fill(rng, input, 0, 1);
  XnnArena arena;
  xnn_arena_init(&arena, g_arena_mem, sizeof(g_arena_mem));
  std::vector<XnnOp> ops(layers.size());
  // Create and setup draw on the arena only, never on the libc heap.
  g_heap_calls = 0;
  g_counting = true;
  for (size_t i = 0; i < layers.size(); ++i) {
    const Status c = xnn_op_create(&arena, layers[i], scratch.data(), scratch.size(), &ops[i]);
    const float* src = i == 0 ? input.data() : (i % 2 ? act_a.data() : act_b.data());
    float* dst = i % 2 ? act_b.data() : act_a.data();
    const Status u = ok(c) ? xnn_op_setup(&ops[i], src, dst) : c;
    g_counting = false;
    REQUIRE(ok(c));
    REQUIRE(ok(u));
    g_counting = true;
  }
  g_counting = false;
  CHECK(g_heap_calls.load() == 0);
  const size_t used = xnn_arena_used_bytes(arena);
  WARN("default network: XNNPACK arena used " << used << " bytes in " << arena.calls << " calls");
  CHECK(used > 1800000);  // at least the packed f32 weights (~1.84 MB)
  CHECK(used < 4u << 20);

  const int runs = 20;
  g_heap_calls = 0;
  g_counting = true;
  for (int r = 0; r < runs; ++r)
    for (auto& op : ops) REQUIRE(ok(xnn_op_run(&op)));
  g_counting = false;
  CHECK(g_heap_calls.load() == 0);
  CHECK(xnn_arena_used_bytes(arena) == used);  // run takes nothing from the arena

  // The interposer itself must see calls, or the zero above proves nothing.
  g_counting = true;
  void* volatile p = malloc(32);
  free(p);
  g_counting = false;
  CHECK(g_heap_calls.load() == 2);

  // Same network through the reference, layer by layer with the XNNPACK
  // output as the next input, so each layer is judged on its own.
  std::vector<float> ref(64 * 64 * 16);
  for (size_t i = 0; i < layers.size(); ++i) {
    const float* src = i == 0 ? input.data() : (i % 2 ? act_a.data() : act_b.data());
    const float* xnn_out = i % 2 ? act_b.data() : act_a.data();
    const XnnLayer& l = layers[i];
    // Rerun layer i alone: later layers overwrote the ping-pong buffer.
    for (size_t j = 0; j <= i; ++j) REQUIRE(ok(xnn_op_run(&ops[j])));
    if (l.kind == XnnOpKind::kConv2d) {
      conv2d_f32_ref(l.conv, src, l.weight, l.bias, l.act, ref.data());
    } else {
      fc_f32_ref(l.fc_in, l.fc_out, src, l.weight, l.bias, l.act, ref.data());
    }
    const size_t n_out = xnn_layer_output_floats(l);
    const size_t n_in = xnn_layer_input_floats(l);
    double max_rel = 0, max_abs_ref = 0;
    for (size_t k = 0; k < n_out; ++k) max_abs_ref = std::max(max_abs_ref, std::fabs(double(ref[k])));
    for (size_t k = 0; k < n_out; ++k) {
      const double d = std::fabs(double(xnn_out[k]) - ref[k]);
      max_rel = std::max(max_rel, d / (max_abs_ref + 1e-30));
    }
    INFO("layer " << i << " inputs " << n_in);
    // Relative to the layer's largest output: 1e-5 is ~170 float ulps.
    CHECK(max_rel < 1e-5);
    WARN("layer " << i << ": max |xnn - ref| / max|ref| = " << max_rel);
  }
  for (auto& op : ops) xnn_op_destroy(&op);
}
