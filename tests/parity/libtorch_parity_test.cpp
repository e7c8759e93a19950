// The runtime's network (reference backend on every available ISA, and the
// XNNPACK backend when built) against HbwModule, the same .hbw weights run by
// plain libtorch ops. Both see the identical crop: the one the estimator's
// own adapter produced (Estimator::input_crop), so the test covers the
// runtime's layer chain, weight layouts (HWIO conv, [in][out] fc, NHWC
// flatten) and head layout, not the adapter.
//
// Tolerance: max |runtime - libtorch| <= 1e-4 * (1 + max |libtorch|) over a
// head vector. Both are fp32 with different summation orders (libtorch's
// im2col + GEMM vs the kernels' direct loops), so only rounding differs.
// The model is models/default.hbw, or the file named by HBEO_PARITY_MODEL.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "codegen.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/isa.h"
#include "hbw.h"
#include "weights_file.h"

#include "../../firmware_demo/frame.h"

// Catch after the libtorch headers (their macros clash otherwise).
#include <catch2/catch.hpp>

namespace {

using hbeo::Status;
namespace k = hbeo::kernels;

std::string model_path() {
  const char* env = std::getenv("HBEO_PARITY_MODEL");
  if (env != nullptr && env[0] != '\0') return env;
  return std::string(HBEO_SOURCE_DIR) + "/models/default.hbw";
}

// The model twice: as the runtime's descriptor and as the libtorch module.
struct Models {
  std::unique_ptr<hbeo::codegen::LoadedModel> lm{new hbeo::codegen::LoadedModel};
  hbeo::learn::HbwModule torch_net;
  int head_n = 0;
};

const Models& models() {
  static Models* m = [] {
    auto* out = new Models;
    std::string err;
    const std::string path = model_path();
    hbeo::codegen::WeightsFile wf;
    if (!hbeo::codegen::read_weights(path, &wf, &err) ||
        !hbeo::codegen::load_model(wf, "parity", out->lm.get(), &err)) {
      FAIL("runtime model " << path << ": " << err);
    }
    hbeo::learn::HbwFile hf;
    if (!hbeo::codegen::read_weights(path, &hf, &err) || !out->torch_net.load(hf, &err))
      FAIL("libtorch model " << path << ": " << err);
    out->head_n = hbeo::model_head_outputs(out->lm->desc);
    return out;
  }();
  return *m;
}

struct Arena {
  std::vector<uint8_t> mem;
  void* base = nullptr;
  std::size_t size = 0;
  explicit Arena(std::size_t n) : mem(n + 64) {
    const auto p = reinterpret_cast<std::uintptr_t>(mem.data());
    base = mem.data() + ((64 - p % 64) % 64);
    size = n;
  }
};

// One estimator per backend, in likelihood mode: begin() then needs no
// decoded shape, so any head (even one decoding to an empty shape) is fine.
struct Runner {
  Arena arena;
  hbeo::Estimator est;
  Status init_status;
  explicit Runner(hbeo::Backend b)
      : arena(hbeo::arena_bytes(models().lm->desc, b) + 64) {
    hbeo::Options o = hbeo::Options::paper();
    o.backend = b;
    o.mode = hbeo::Mode::kLikelihood;
    o.pose_classes_only = false;  // the network's outputs for every view, whatever its class
    init_status = est.init(arena.base, arena.size, &models().lm->desc, o);
  }
};

// Running maximum of the error measure, for the report.
struct ErrStats {
  double max_abs = 0.0, max_rel = 0.0;  // rel = max|d| / (1 + max|ref|)
  int cases = 0;
};

// Compares one head vector with libtorch's; true when within tolerance.
bool within(const float* got, const std::vector<float>& ref, ErrStats* st) {
  double dmax = 0.0, rmax = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    dmax = std::fmax(dmax, std::fabs(double(got[i]) - double(ref[i])));
    rmax = std::fmax(rmax, std::fabs(double(ref[i])));
  }
  const double rel = dmax / (1.0 + rmax);
  st->max_abs = std::fmax(st->max_abs, dmax);
  st->max_rel = std::fmax(st->max_rel, rel);
  ++st->cases;
  return std::isfinite(dmax) && rel <= 1e-4;
}

std::vector<k::Isa> available_isas() {
  std::vector<k::Isa> v;
  for (k::Isa i : {k::Isa::kScalar, k::Isa::kSse2, k::Isa::kAvx2, k::Isa::kAvx512, k::Isa::kNeon})
    if (k::isa_available(i)) v.push_back(i);
  return v;
}

struct Totals {
  ErrStats ref, xnn;
  int views = 0;
  std::vector<float> last;  // libtorch head of the last compared view
};

// The whole comparison for one view. Returns false when the adapter rejects
// the view (random masks may be too small); everything else is checked.
bool compare_view(const hbeo::View& view, Totals* tot) {
  const Models& m = models();
  const hbeo::ModelDesc& d = m.lm->desc;
  static Runner ref(hbeo::Backend::kReference);
  REQUIRE(ref.init_status == Status::kOk);

  // The crop the runtime is expected to build, computed here independently.
  k::AdapterParams ap;
  ap.crop = d.input;
  ap.margin = d.adapter_margin;
  ap.background = d.adapter_background;
  std::vector<float> crop(std::size_t(d.input) * d.input);
  std::vector<uint8_t> mask(crop.size());
  k::AdapterInfo info;
  const Status as = k::adapt_view(view.image, view.camera, ap, crop.data(), mask.data(), &info);
  const Status bs = ref.est.begin(view, 1, 1);
  CHECK(bs == as);  // the estimator rejects exactly what its adapter rejects
  if (as != Status::kOk) return false;
  REQUIRE(bs == Status::kOk);
  // The runtime's network input is bit for bit that crop.
  REQUIRE(std::memcmp(ref.est.frame().crop_depth, crop.data(), crop.size() * sizeof(float)) == 0);

  const std::vector<float> want = m.torch_net.forward(ref.est.frame().crop_depth);
  REQUIRE(int(want.size()) == m.head_n);

  // Reference backend on each ISA: within tolerance of libtorch, and every
  // ISA the same bits as the scalar one (isa.h's promise, seen end to end).
  const k::Isa saved = k::isa_active();
  std::vector<float> first;
  for (k::Isa isa : available_isas()) {
    REQUIRE(k::isa_force(isa));
    REQUIRE(ref.est.begin(view, 1, 1) == Status::kOk);
    const float* got = ref.est.frame().head;
    INFO("reference backend, isa " << k::isa_name(isa));
    CHECK(within(got, want, &tot->ref));
    if (first.empty()) {
      first.assign(got, got + m.head_n);
    } else {
      CHECK(std::memcmp(first.data(), got, first.size() * sizeof(float)) == 0);
    }
  }
  REQUIRE(k::isa_force(saved));

  if (hbeo::arena_bytes(d, hbeo::Backend::kXnnpack) != 0) {
    static Runner xnn(hbeo::Backend::kXnnpack);
    REQUIRE(xnn.init_status == Status::kOk);
    REQUIRE(xnn.est.begin(view, 1, 1) == Status::kOk);
    REQUIRE(std::memcmp(xnn.est.frame().crop_depth, crop.data(), crop.size() * sizeof(float)) == 0);
    INFO("XNNPACK backend");
    CHECK(within(xnn.est.frame().head, want, &tot->xnn));
  }
  tot->last = want;
  ++tot->views;
  return true;
}

// A random segmented depth image: a few random ellipses and rectangles (some
// touching the border), per-pixel random depth, random pinhole or
// orthographic camera. The crops it gives span the adapter's output range.
struct RandomView {
  int w, h;
  std::vector<float> depth_m;
  std::vector<uint16_t> depth_mm;
  std::vector<uint8_t> mask;
  hbeo::View v;
  explicit RandomView(std::mt19937& rng) {
    std::uniform_int_distribution<int> dim(3, 200);
    w = dim(rng);
    h = dim(rng);
    const std::size_t n = std::size_t(w) * h;
    mask.assign(n, 0);
    depth_m.assign(n, 0.0f);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const int blobs = 1 + int(rng() % 4);
    for (int b = 0; b < blobs; ++b) {
      const float cx = u(rng) * w, cy = u(rng) * h;
      const float rx = 1.0f + u(rng) * w * 0.5f, ry = 1.0f + u(rng) * h * 0.5f;
      const bool rect = rng() % 2 == 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const float dx = (x + 0.5f - cx) / rx, dy = (y + 0.5f - cy) / ry;
          const bool in = rect ? (std::fabs(dx) <= 1 && std::fabs(dy) <= 1) : dx * dx + dy * dy <= 1;
          if (in) mask[std::size_t(y) * w + x] = 1;
        }
    }
    const float base = 0.3f + 4.0f * u(rng), spread = 0.5f * u(rng);
    for (std::size_t i = 0; i < n; ++i)
      if (mask[i]) depth_m[i] = base + spread * u(rng);
    v.image.width = w;
    v.image.height = h;
    v.image.mask = mask.data();
    if (rng() % 4 == 0) {  // the uint16 millimetre path too
      depth_mm.assign(n, 0);
      for (std::size_t i = 0; i < n; ++i)
        if (mask[i]) depth_mm[i] = uint16_t(1 + depth_m[i] * 1000.0f);
      v.image.depth_mm = depth_mm.data();
    } else {
      v.image.depth_m = depth_m.data();
    }
    const float f = 50.0f + 500.0f * u(rng);
    v.camera = k::Camera{f, f, w * u(rng), h * u(rng), rng() % 3 == 0 ? 1 : 0};
  }
};

// An ellipsoid rendered through a pinhole camera (exact ray intersection):
// smooth depth, a real silhouette, the crop a sensor would give.
struct BlobView {
  static constexpr int W = 160, H = 120;
  std::vector<float> depth = std::vector<float>(W * H, 0.0f);
  std::vector<uint8_t> mask = std::vector<uint8_t>(W * H, 0);
  hbeo::View v;
  BlobView(float ax, float ay, float az, float yaw, float pitch) {
    const float fx = 140.0f, cx = 83.0f, cy = 57.0f, cz = 2.0f;
    const float cyw = std::cos(yaw), syw = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch);
    // R = Rx(pitch) * Ry(yaw); rows map camera directions into object axes.
    const float R[9] = {cyw, 0, syw, sp * syw, cp, -sp * cyw, -cp * syw, sp, cp * cyw};
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float dc[3] = {(x + 0.5f - cx) / fx, (y + 0.5f - cy) / fx, 1.0f};
        const float oc[3] = {0.1f, -0.05f, -cz};  // camera centre minus object centre
        float d[3], o[3];
        for (int r = 0; r < 3; ++r) {  // into the object frame: R^T
          d[r] = R[0 * 3 + r] * dc[0] + R[1 * 3 + r] * dc[1] + R[2 * 3 + r] * dc[2];
          o[r] = R[0 * 3 + r] * oc[0] + R[1 * 3 + r] * oc[1] + R[2 * 3 + r] * oc[2];
        }
        const float s[3] = {ax, ay, az};
        double A = 0, B = 0, C = -1;
        for (int r = 0; r < 3; ++r) {
          A += double(d[r] / s[r]) * (d[r] / s[r]);
          B += 2.0 * double(o[r] / s[r]) * (d[r] / s[r]);
          C += double(o[r] / s[r]) * (o[r] / s[r]);
        }
        const double disc = B * B - 4 * A * C;
        if (disc < 0) continue;
        const double t = (-B - std::sqrt(disc)) / (2 * A);
        if (t <= 0) continue;
        mask[std::size_t(y) * W + x] = 1;
        depth[std::size_t(y) * W + x] = float(t);  // dc has z = 1: t is the depth
      }
    v.image.width = W;
    v.image.height = H;
    v.image.depth_m = depth.data();
    v.image.mask = mask.data();
    v.camera = k::Camera{fx, fx, cx, cy, 0};
  }
};

}  // namespace

TEST_CASE("parity: the model loads the same on both sides") {
  const Models& m = models();
  const hbeo::ModelDesc& d = m.lm->desc;
  REQUIRE(hbeo::validate_model(&d, nullptr) == Status::kOk);
  CHECK(m.torch_net.input == d.input);
  // A crop of background gives a head of the runtime's length.
  std::vector<float> crop(std::size_t(d.input) * d.input, d.adapter_background);
  CHECK(int(m.torch_net.forward(crop.data()).size()) == m.head_n);
}

TEST_CASE("parity: rendered ellipsoid blobs and the committed sample frames") {
  Totals tot;
  std::vector<std::vector<float>> heads;
  const float shapes[][5] = {{0.5f, 0.2f, 0.25f, 0.3f, 0.4f},
                             {0.3f, 0.3f, 0.5f, -1.1f, 0.2f},
                             {0.45f, 0.15f, 0.15f, 2.5f, -0.3f}};
  for (const auto& s : shapes) {
    BlobView b(s[0], s[1], s[2], s[3], s[4]);
    REQUIRE(compare_view(b.v, &tot));
    heads.push_back(tot.last);
  }
  const char* frames[] = {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25",
                          "sofa_az300_el15"};
  for (const char* name : frames) {
    const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
    std::vector<uint16_t> depth(cap);
    std::vector<uint8_t> mask(cap);
    hbeo::demo::FrameHeader h{};
    const std::string path = std::string(HBEO_SOURCE_DIR) + "/firmware_demo/frames/" + name + ".hbf";
    REQUIRE(hbeo::demo::read_frame(path.c_str(), &h, depth.data(), mask.data(), cap));
    const hbeo::View v = hbeo::demo::frame_view(h, depth.data(), mask.data());
    INFO("frame " << name);
    REQUIRE(compare_view(v, &tot));
    heads.push_back(tot.last);
  }
  // The network is not constant: different objects give different heads
  // (a parity of two constant outputs would prove little).
  for (std::size_t i = 1; i < heads.size(); ++i) CHECK(heads[i] != heads[0]);
  WARN("real-looking crops: " << tot.views << " views; reference backend max |diff| "
                              << tot.ref.max_abs << ", relative " << tot.ref.max_rel
                              << "; XNNPACK max |diff| " << tot.xnn.max_abs << ", relative "
                              << tot.xnn.max_rel);
}

TEST_CASE("parity: random segmented views") {
  std::mt19937 rng(20261213u);
  Totals tot;
  int rejected = 0;
  for (int it = 0; it < 200; ++it) {
    RandomView rv(rng);
    if (!compare_view(rv.v, &tot)) ++rejected;
  }
  CHECK(tot.views >= 150);  // the generator's masks are mostly usable ones
  WARN("random views: " << tot.views << " compared (" << rejected
                        << " rejected by the adapter); reference max |diff| " << tot.ref.max_abs
                        << ", relative " << tot.ref.max_rel << "; XNNPACK max |diff| "
                        << tot.xnn.max_abs << ", relative " << tot.xnn.max_rel);
}
