// Network peers on one thread, measured in one program so the ratios come
// from one run: the same .hbw weights as
//   net/hbeo_ref   the runtime's reference layer chain (Estimator::run_network's
//                  loop over kernels conv2d_f32 / fc_f32, active ISA)
//   net/xnnpack    the runtime's XNNPACK network (detail::xnn_net_init/run)
//   net/libtorch   HbwModule, eager libtorch ops
//   net/opencv_dnn the same graph built in cv::dnn layer by layer
// on the crop the estimator's adapter makes of a committed sample frame.
// Before timing, every peer's head is checked against the reference within
// max |diff| <= 1e-4 * (1 + max |ref|) (tests/parity for the libtorch side).
//
// --callgrind=<name>:<n> runs n forwards of one peer inside
// peers_callgrind_loop and exits, for
//   valgrind --tool=callgrind --toggle-collect='*peers_callgrind_loop*'
// (instructions per forward = Ir / n, repeatable on a loaded machine).
// HBEO_PEERS_MODEL names another model file (default models/default.hbw).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#if defined(HBEO_PEERS_FULL) && defined(HBEO_HAVE_OPENCV)
#include <dlfcn.h>
#include <torch/torch.h>

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "../firmware_demo/frame.h"
#include "aligned.h"
#ifdef HBEO_HAVE_XNNPACK
#include "../runtime/src/runtime_internal.h"
#endif
#include "codegen.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"
#include "hbw.h"
#include "weights_file.h"

namespace {

using hbeo::Status;
namespace k = hbeo::kernels;

struct Peers {
  std::unique_ptr<hbeo::codegen::LoadedModel> lm{new hbeo::codegen::LoadedModel};
  hbeo::learn::HbwModule torch_net;
  torch::Tensor torch_in;
  cv::dnn::Net cv_net;
  cv::Mat cv_in;
  // Each network's input and activations 64-byte aligned, as in the arena.
  hbeo::codegen::AlignedVector<float> crop, act0, act1, head;
  std::vector<float> ref_head;
  std::vector<uint8_t> xnn_mem;
  void* xnn = nullptr;
  hbeo::codegen::AlignedVector<float> xnn_act0, xnn_act1, xnn_head;
  int head_n = 0;
};
Peers g;

bool fail(const std::string& why) {
  std::fprintf(stderr, "peers: %s\n", why.c_str());
  return false;
}

// Estimator::run_network's reference loop, on the bench's own buffers.
void hbeo_ref_forward() {
  const hbeo::ModelDesc& m = g.lm->desc;
  const float* in = g.crop.data();
  float* act[2] = {g.act0.data(), g.act1.data()};
  for (int i = 0; i < m.n_layers; ++i) {
    const hbeo::LayerDesc& l = m.layers[i];
    float* out = (i + 1 == m.n_layers) ? g.head.data() : act[i % 2];
    if (l.kind == hbeo::LayerKind::kConv) {
      k::Conv2dShape cs{l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad};
      k::conv2d_f32(cs, in, l.weight, l.bias, l.act, out);
    } else {
      k::fc_f32(l.in_c, l.out_c, in, l.weight, l.bias, l.act, out);
    }
    in = out;
  }
}

// The same graph in OpenCV DNN: Convolution blobs OIHW + bias, InnerProduct
// blobs [out][in]; OpenCV flattens NCHW, so the first fc's inputs are
// permuted from the .hbw's NHWC order (docs/weights-format.md).
cv::dnn::Net build_cv_net(const hbeo::ModelDesc& m) {
  cv::dnn::Net net;
  bool after_conv = false;
  int ph = 0, pw = 0, pc = 0;  // shape of the last conv output
  for (int i = 0; i < m.n_layers; ++i) {
    const hbeo::LayerDesc& l = m.layers[i];
    cv::dnn::LayerParams lp;
    lp.name = "layer" + std::to_string(i);
    if (l.kind == hbeo::LayerKind::kConv) {
      lp.type = "Convolution";
      lp.set("kernel_size", l.kernel);
      lp.set("stride", l.stride);
      lp.set("pad", l.pad);
      lp.set("num_output", l.out_c);
      lp.set("bias_term", true);
      const int kk = l.kernel, ci = l.in_c, co = l.out_c;
      const int sz[4] = {co, ci, kk, kk};
      cv::Mat w(4, sz, CV_32F);
      float* wp = w.ptr<float>();
      for (int o = 0; o < co; ++o)
        for (int c = 0; c < ci; ++c)
          for (int y = 0; y < kk; ++y)
            for (int x = 0; x < kk; ++x)
              wp[((o * ci + c) * kk + y) * kk + x] = l.weight[((y * kk + x) * ci + c) * co + o];
      cv::Mat b(1, co, CV_32F);
      std::memcpy(b.ptr<float>(), l.bias, sizeof(float) * co);
      lp.blobs = {w, b};
      after_conv = true;
      ph = l.out_h, pw = l.out_w, pc = l.out_c;
    } else {
      lp.type = "InnerProduct";
      lp.set("num_output", l.out_c);
      lp.set("bias_term", true);
      lp.set("axis", 1);
      const int in = l.in_c, out = l.out_c;
      cv::Mat w(out, in, CV_32F);
      for (int o = 0; o < out; ++o) {
        float* row = w.ptr<float>(o);
        if (after_conv) {  // NCHW position c*H*W + y*W + x <- NHWC (y*W + x)*C + c
          for (int c = 0; c < pc; ++c)
            for (int y = 0; y < ph; ++y)
              for (int x = 0; x < pw; ++x)
                row[(c * ph + y) * pw + x] = l.weight[std::size_t((y * pw + x) * pc + c) * out + o];
        } else {
          for (int j = 0; j < in; ++j) row[j] = l.weight[std::size_t(j) * out + o];
        }
      }
      cv::Mat b(1, out, CV_32F);
      std::memcpy(b.ptr<float>(), l.bias, sizeof(float) * out);
      lp.blobs = {w, b};
      after_conv = false;
    }
    net.addLayerToPrev(lp.name, lp.type, lp);
    if (l.act == k::Act::kRelu) {
      cv::dnn::LayerParams rp;
      net.addLayerToPrev(lp.name + "_relu", "ReLU", rp);
    }
  }
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

// max |got - ref| / (1 + max |ref|), the parity measure.
double rel_err(const float* got, const std::vector<float>& ref) {
  double d = 0, r = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    d = std::max(d, double(std::abs(got[i] - ref[i])));
    r = std::max(r, double(std::abs(ref[i])));
  }
  return d / (1.0 + r);
}

// libtorch's fc layers call the system BLAS; when that is OpenBLAS (Debian's
// alternative), torch::set_num_threads does not reach it and its own pool
// would run a second thread (measured: 2x the wall time of the CPU time).
void single_thread_blas() {
  using SetFn = void (*)(int);
  if (auto f = reinterpret_cast<SetFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(1);
}

bool setup() {
  torch::set_num_threads(1);
  cv::setNumThreads(1);
  single_thread_blas();
  const char* env = std::getenv("HBEO_PEERS_MODEL");
  const std::string path = (env && env[0]) ? std::string(env)
                                           : std::string(HBEO_SOURCE_DIR_BENCH) + "/models/default.hbw";
  std::string err;
  hbeo::codegen::WeightsFile wf;
  if (!hbeo::codegen::read_weights(path, &wf, &err) ||
      !hbeo::codegen::load_model(wf, "peers", g.lm.get(), &err))
    return fail(path + ": " + err);
  hbeo::learn::HbwFile hf;
  if (!hbeo::codegen::read_weights(path, &hf, &err) || !g.torch_net.load(hf, &err))
    return fail(path + ": " + err);
  const hbeo::ModelDesc& m = g.lm->desc;
  g.head_n = hbeo::model_head_outputs(m);

  // The crop: the estimator's own adapter output for a sample frame.
  const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
  std::vector<uint16_t> depth(cap);
  std::vector<uint8_t> mask(cap);
  hbeo::demo::FrameHeader h{};
  const std::string frame = std::string(HBEO_SOURCE_DIR_BENCH) + "/firmware_demo/frames/car_az40_el20.hbf";
  if (!hbeo::demo::read_frame(frame.c_str(), &h, depth.data(), mask.data(), cap))
    return fail("cannot read " + frame);
  const hbeo::View v = hbeo::demo::frame_view(h, depth.data(), mask.data());
  hbeo::Options o = hbeo::Options::paper();
  o.mode = hbeo::Mode::kLikelihood;
  std::vector<uint8_t> arena(hbeo::arena_bytes(m) + 64);
  uint8_t* base = arena.data() + (64 - reinterpret_cast<std::uintptr_t>(arena.data()) % 64) % 64;
  {
    hbeo::Estimator est;
    if (est.init(base, hbeo::arena_bytes(m), &m, o) != Status::kOk || est.begin(v, 1, 1) != Status::kOk)
      return fail(std::string("estimator: ") + est.message());
    g.crop.assign(est.frame().crop_depth, est.frame().crop_depth + m.input * m.input);
    g.ref_head.assign(est.frame().head, est.frame().head + g.head_n);
  }

  std::size_t amax = 0;
  for (int i = 0; i < m.n_layers; ++i) {
    const hbeo::LayerDesc& l = m.layers[i];
    amax = std::max(amax, std::size_t(l.out_h) * l.out_w * l.out_c);
  }
  g.act0.assign(amax, 0.f);
  g.act1.assign(amax, 0.f);
  g.head.assign(g.head_n, 0.f);
  hbeo_ref_forward();
  if (std::memcmp(g.head.data(), g.ref_head.data(), sizeof(float) * g.head_n) != 0)
    return fail("the bench's reference loop differs from the estimator's network");

#ifdef HBEO_HAVE_XNNPACK
  const std::size_t xb = hbeo::detail::xnn_net_bytes(m);
#else
  const std::size_t xb = 0;
#endif
  if (xb != 0) {
#ifdef HBEO_HAVE_XNNPACK
    g.xnn_mem.assign(xb + 64, 0);
    uint8_t* xm = g.xnn_mem.data() + (64 - reinterpret_cast<std::uintptr_t>(g.xnn_mem.data()) % 64) % 64;
    g.xnn_act0.assign(amax, 0.f);
    g.xnn_act1.assign(amax, 0.f);
    g.xnn_head.assign(g.head_n, 0.f);
    std::size_t used = 0;
    // Ping-pong layer outputs, the last one into the head.
    float* outs[hbeo::kMaxLayers];
    for (int i = 0; i < m.n_layers; ++i)
      outs[i] = i + 1 == m.n_layers ? g.xnn_head.data() : (i % 2 ? g.xnn_act1 : g.xnn_act0).data();
    if (hbeo::detail::xnn_net_init(xm, xb, m, g.crop.data(), outs, &g.xnn, &used) != Status::kOk ||
        hbeo::detail::xnn_net_run(g.xnn) != Status::kOk)
      return fail("XNNPACK network init/run failed");
#endif
  }

  g.torch_in = torch::from_blob(g.crop.data(), {1, 1, m.input, m.input}, torch::kFloat32).clone();
  const torch::Tensor ty = g.torch_net.forward(g.torch_in).contiguous();

  g.cv_net = build_cv_net(m);
  const int isz[4] = {1, 1, m.input, m.input};
  g.cv_in = cv::Mat(4, isz, CV_32F);
  std::memcpy(g.cv_in.ptr<float>(), g.crop.data(), sizeof(float) * g.crop.size());
  g.cv_net.setInput(g.cv_in);
  const cv::Mat cy = g.cv_net.forward().clone();
  if (int(cy.total()) != g.head_n || int(ty.numel()) != g.head_n) return fail("peer head sizes differ");

  const double e_t = rel_err(ty.data_ptr<float>(), g.ref_head);
  const double e_c = rel_err(cy.ptr<float>(), g.ref_head);
  const double e_x = xb ? rel_err(g.xnn_head.data(), g.ref_head) : 0.0;
  std::fprintf(stderr,
               "peers: model %s, %d head outputs, isa %s; max|diff|/(1+max|ref|) vs hbeo_ref: "
               "libtorch %.3g, opencv_dnn %.3g, xnnpack %.3g\n",
               path.c_str(), g.head_n, k::isa_name(k::isa_active()), e_t, e_c, e_x);
  if (e_t > 1e-4 || e_c > 1e-4 || e_x > 1e-4) return fail("a peer is outside the 1e-4 tolerance");
  return true;
}

void BM_hbeo_ref(benchmark::State& st) {
  for (auto _ : st) {
    hbeo_ref_forward();
    benchmark::DoNotOptimize(g.head.data());
    benchmark::ClobberMemory();
  }
}
void xnn_run() {
#ifdef HBEO_HAVE_XNNPACK
  hbeo::detail::xnn_net_run(g.xnn);
#endif
}
void BM_xnnpack(benchmark::State& st) {
  for (auto _ : st) {
    xnn_run();
    benchmark::DoNotOptimize(g.xnn_head.data());
    benchmark::ClobberMemory();
  }
}
void BM_libtorch(benchmark::State& st) {
  for (auto _ : st) {
    torch::Tensor y = g.torch_net.forward(g.torch_in);
    benchmark::DoNotOptimize(y.data_ptr<float>());
  }
}
void BM_opencv_dnn(benchmark::State& st) {
  for (auto _ : st) {
    g.cv_net.setInput(g.cv_in);
    cv::Mat y = g.cv_net.forward();
    benchmark::DoNotOptimize(y.data);
  }
}

}  // namespace

namespace {
// One forward of a peer without the benchmark loop (callgrind mode).
void forward_once(const std::string& name) {
  if (name == "hbeo_ref") {
    hbeo_ref_forward();
  } else if (name == "xnnpack") {
    xnn_run();
  } else if (name == "libtorch") {
    torch::Tensor y = g.torch_net.forward(g.torch_in);
  } else {
    g.cv_net.setInput(g.cv_in);
    cv::Mat y = g.cv_net.forward();
  }
}
std::string g_cg_name;
}  // namespace

// Outside the anonymous namespace and never inlined: callgrind's
// --toggle-collect matches this name.
extern "C" __attribute__((noinline)) void peers_callgrind_loop(int n) {
  for (int i = 0; i < n; ++i) forward_once(g_cg_name);
  asm volatile("" ::: "memory");
}

int main(int argc, char** argv) {
  std::vector<char*> args;
  std::string cg;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--callgrind=", 12) == 0) {
      cg = argv[i] + 12;
    } else {
      args.push_back(argv[i]);
    }
  }
  if (!setup()) return 1;
  if (!cg.empty()) {
    const std::size_t colon = cg.find(':');
    g_cg_name = cg.substr(0, colon);
    const int n = colon == std::string::npos ? 10 : std::atoi(cg.c_str() + colon + 1);
    if (g_cg_name == "xnnpack" && g.xnn == nullptr) {
      fail("no XNNPACK in this build");
      return 1;
    }
    forward_once(g_cg_name);  // warm-up outside the counted region
    peers_callgrind_loop(n);
    return 0;
  }
  benchmark::RegisterBenchmark("net/hbeo_ref", BM_hbeo_ref);
  if (g.xnn != nullptr) benchmark::RegisterBenchmark("net/xnnpack", BM_xnnpack);
  benchmark::RegisterBenchmark("net/libtorch", BM_libtorch);
  benchmark::RegisterBenchmark("net/opencv_dnn", BM_opencv_dnn);
  int ac = int(args.size());
  benchmark::Initialize(&ac, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
#ifdef HBEO_HAVE_XNNPACK
  if (g.xnn != nullptr) hbeo::detail::xnn_net_release(g.xnn);
#endif
  return 0;
}

#else  // without the trainer library or OpenCV there is nothing to compare

// A peer that cannot be built is a failure, not a quiet skip: scripts/bench
// promises net/libtorch and net/opencv_dnn beside the runtime's rows.
int main(int, char**) {
  std::fprintf(stderr,
               "bench_peers_bench: built without hbeo_training_learn (libtorch) or OpenCV: "
               "configure with -DHBEO_BUILD_TRAINING=ON and install libopencv-dev (scripts/bootstrap)\n");
  return 1;
}

#endif
