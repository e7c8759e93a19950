// Bad input, row by row: every row of docs/runtime.md "Bad input" is one
// check here. For each input the estimator is first given a good view (so a
// stale pose would show), then the bad one; the row states the status the call
// returns, that the message is set, and what result() says afterwards. Every
// result returned with kOk or kDeadline goes through the shared pose check
// (tests/common/pose_check.h).
//
// HBEO_BAD_INPUT_TABLE=1 prints each row (status, result status, message) as
// the markdown table of docs/runtime.md.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "common/pose_check.h"
#include "runtime_test_util.h"

using namespace rt_test;
using hbeo::Status;
namespace k = hbeo::kernels;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

const char* sname(Status s) {
  switch (s) {
    case Status::kOk: return "kOk";
    case Status::kInvalidArgument: return "kInvalidArgument";
    case Status::kSizeTooLarge: return "kSizeTooLarge";
    case Status::kEmptyMask: return "kEmptyMask";
    case Status::kMaskTooSmall: return "kMaskTooSmall";
    case Status::kDegenerateMask: return "kDegenerateMask";
    case Status::kBadDepth: return "kBadDepth";
    case Status::kScratchTooSmall: return "kScratchTooSmall";
    case Status::kBadModel: return "kBadModel";
    case Status::kNotReady: return "kNotReady";
    case Status::kBudgetExhausted: return "kBudgetExhausted";
    case Status::kBackendError: return "kBackendError";
    case Status::kDeadline: return "kDeadline";
    case Status::kNoCandidate: return "kNoCandidate";
    case Status::kPoseUnsupported: return "kPoseUnsupported";
  }
  return "?";
}

bool print_table() {
  const char* e = std::getenv("HBEO_BAD_INPUT_TABLE");
  return e != nullptr && e[0] == '1';
}

void table_row(const char* input, Status call, const hbeo::Result& r, const char* msg) {
  if (!print_table()) return;
  const bool pose = r.status == Status::kOk || r.status == Status::kDeadline;
  std::printf("| %s | `%s` | `%s`, %s | %s |\n", input, sname(call), sname(r.status),
              pose ? "pose checked" : "no pose", msg);
}

// Passes when a result returned with kOk / kDeadline holds a valid pose.
void require_pose_ok(const hbeo::Result& r) {
  const char* why = hbeo_test::check_result(r);
  INFO("pose check: " << (why ? why : "ok"));
  CHECK(why == nullptr);
}

// The result after a failed begin(): no pose, the failure's status.
void require_no_pose(const hbeo::Result& r, Status want) {
  CHECK(r.status == want);
  CHECK(r.n_top == 0);
  CHECK(r.steps_done == 0);
}

uint64_t tick_clock(void* ctx) { return ++*static_cast<uint64_t*>(ctx); }
uint64_t past_clock(void*) { return 1000; }

// One estimator on the default model that has just answered a good view, so
// a bad view that leaves anything behind shows it.
struct Rig {
  Arena arena{model::kArenaBytes};
  hbeo::Estimator est;
  Synthetic good{80, 60, 20, 15, 50, 40};
  // Every class gets a pose (Options::pose_classes_only off): these rows are
  // about the input; the class row is its own test case.
  explicit Rig(hbeo::Options o = hbeo::Options::paper()) {
    o.pose_classes_only = false;
    REQUIRE(est.init(arena.base, arena.size, &model::kModel, o) == Status::kOk);
  }
  void prime() {
    hbeo::Result r;
    REQUIRE(est.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kOk);
    REQUIRE(est.result().status == Status::kOk);
    REQUIRE(est.result().n_top > 0);
  }
  // estimate() of a bad view after a good one: the returned status, the
  // copied result and result() all say the same, none holds a pose unless it
  // is kOk / kDeadline (then checked).
  Status expect(const char* row, const hbeo::View& v, Status want, int budget = 3) {
    prime();
    hbeo::Result r;
    hbeo::Budget b;
    b.steps = budget;
    const Status s = est.estimate(v, b, 1, &r);
    const char* msg = est.message();
    INFO("row: " << row << "; got " << sname(s) << " (" << msg << ")");
    CHECK(s == want);
    CHECK(std::strlen(est.message()) > 0);
    if (s == Status::kOk || s == Status::kDeadline) {
      CHECK(r.status == s);
      CHECK(est.result().status == s);
      require_pose_ok(r);
      require_pose_ok(est.result());
    } else {
      CHECK(std::strlen(est.message()) > 5);
      CHECK(std::strcmp(est.message(), "ok") != 0);
      require_no_pose(r, s);
      require_no_pose(est.result(), s);
      // Nothing to step on: a failed begin leaves no frame.
      CHECK(est.step() == Status::kNotReady);
      CHECK(est.run() == Status::kNotReady);
      require_no_pose(est.result(), s);
    }
    table_row(row, s, est.result(), msg);
    return s;
  }
};

// A synthetic view in uint16 millimetres (same rectangle as Synthetic).
struct SyntheticMm {
  Synthetic f;
  std::vector<uint16_t> mm;
  SyntheticMm(int w, int h, int x0, int y0, int x1, int y1) : f(w, h, x0, y0, x1, y1), mm(f.depth.size(), 0) {
    for (std::size_t i = 0; i < mm.size(); ++i)
      mm[i] = f.mask[i] ? uint16_t(f.depth[i] * 1000.0f + 0.5f) : 0;
  }
  hbeo::View view() const {
    hbeo::View v = f.view();
    v.image.depth_m = nullptr;
    v.image.depth_mm = mm.data();
    return v;
  }
};

const std::size_t kInside = std::size_t(30) * 80 + 35;  // a pixel inside the good mask

}  // namespace

TEST_CASE("bad input: depth inside the mask, float metres", "[bad_input]") {
  Rig rig;
  struct {
    const char* row;
    float d;
    Status want;
  } rows[] = {
      {"depth NaN (one pixel inside the mask, float)", kNaN, Status::kBadDepth},
      {"depth +inf (float)", kInf, Status::kBadDepth},
      {"depth -inf (float)", -kInf, Status::kBadDepth},
      {"depth negative, -1 m (float)", -1.0f, Status::kBadDepth},
      {"depth zero (float)", 0.0f, Status::kBadDepth},
      {"depth -0.0 (float)", -0.0f, Status::kBadDepth},
      {"depth huge, 1e30 m (one pixel, float)", 1e30f, Status::kOk},
      {"depth FLT_MAX (one pixel, float)", std::numeric_limits<float>::max(), Status::kOk},
      {"depth denormal, 1e-40 m (one pixel, float)", 1e-40f, Status::kOk},
  };
  for (const auto& row : rows) {
    Synthetic s = rig.good;
    s.depth[kInside] = row.d;
    rig.expect(row.row, s.view(), row.want);
  }
  {
    Synthetic s = rig.good;
    for (std::size_t i = 0; i < s.depth.size(); ++i)
      if (s.mask[i]) s.depth[i] = 1e30f;
    rig.expect("depth huge, 1e30 m (every mask pixel, float)", s.view(), Status::kOk);
  }
  {
    Synthetic s = rig.good;
    for (std::size_t i = 0; i < s.depth.size(); ++i)
      if (s.mask[i]) s.depth[i] = 1e-40f;
    rig.expect("depth denormal, 1e-40 m (every mask pixel, float)", s.view(), Status::kInvalidArgument);
  }
  {
    // Bad values outside the mask are never read.
    Synthetic s = rig.good;
    for (std::size_t i = 0; i < s.depth.size(); ++i)
      if (!s.mask[i]) s.depth[i] = (i % 2) ? kNaN : -kInf;
    rig.expect("NaN / -inf depth outside the mask only (float)", s.view(), Status::kOk);
  }
}

TEST_CASE("bad input: depth inside the mask, uint16 millimetres", "[bad_input]") {
  Rig rig;
  SyntheticMm s(80, 60, 20, 15, 50, 40);
  rig.expect("uint16 depth, good view", s.view(), Status::kOk);
  s.mm[kInside] = 0;
  rig.expect("depth zero (one pixel, uint16 mm)", s.view(), Status::kBadDepth);
  s.mm[kInside] = 65535;
  rig.expect("depth huge, 65535 mm (one pixel, uint16; NaN / inf / negative cannot be stored)", s.view(),
             Status::kOk);
  for (std::size_t i = 0; i < s.mm.size(); ++i)
    if (s.f.mask[i]) s.mm[i] = 65535;
  rig.expect("depth 65535 mm (every mask pixel, uint16)", s.view(), Status::kOk);
  for (std::size_t i = 0; i < s.mm.size(); ++i)
    if (s.f.mask[i]) s.mm[i] = 1;
  rig.expect("depth 1 mm (every mask pixel, uint16)", s.view(), Status::kOk);
}

TEST_CASE("bad input: masks", "[bad_input]") {
  Rig rig;
  {
    Synthetic s(80, 60, 0, 0, -1, -1);
    rig.expect("empty mask", s.view(), Status::kEmptyMask);
  }
  {
    Synthetic s(80, 60, 10, 10, 10, 10);
    rig.expect("1-pixel mask", s.view(), Status::kMaskTooSmall);
  }
  {
    Synthetic s(80, 60, 10, 5, 10, 50);
    rig.expect("1-wide mask (1 x 46 column)", s.view(), Status::kMaskTooSmall);
    Synthetic t(80, 60, 5, 10, 70, 10);
    rig.expect("1-tall mask (66 x 1 row)", t.view(), Status::kMaskTooSmall);
  }
  {
    Synthetic s(80, 60, 10, 10, 11, 11);
    rig.expect("2x2 mask (the smallest accepted)", s.view(), Status::kOk);
  }
  {
    // Isolated single pixels on a 9-pixel lattice: the bounding box is large,
    // nearest-neighbour resampling keeps a few of them.
    Synthetic s(80, 60, 0, 0, -1, -1);
    for (int y = 3; y < 57; y += 9)
      for (int x = 3; x < 77; x += 9) {
        s.mask[std::size_t(y) * 80 + x] = 1;
        s.depth[std::size_t(y) * 80 + x] = 1.5f;
      }
    rig.expect("speckle-only mask (single pixels every 9 px)", s.view(), Status::kOk);
  }
  {
    // Two speckles far apart: no resampled crop pixel lands on either.
    Synthetic s(640, 480, 0, 0, -1, -1);
    for (int p : {1 * 640 + 1, 470 * 640 + 630}) {
      s.mask[std::size_t(p)] = 1;
      s.depth[std::size_t(p)] = 1.5f;
    }
    rig.expect("speckle-only mask (2 pixels at opposite corners of 640x480)", s.view(), Status::kEmptyMask);
  }
  {
    Synthetic s(80, 60, 0, 0, 30, 25);
    rig.expect("mask touching the top-left border", s.view(), Status::kOk);
    Synthetic t(80, 60, 50, 30, 79, 59);
    rig.expect("mask touching the bottom-right border", t.view(), Status::kOk);
  }
  {
    Synthetic s(80, 60, 0, 0, 79, 59);
    rig.expect("full-frame mask (80x60)", s.view(), Status::kOk);
    Synthetic t(640, 480, 0, 0, 639, 479);
    rig.expect("full-frame mask (640x480)", t.view(), Status::kOk);
  }
  {
    // Mask bytes other than 1 count as object.
    Synthetic s = rig.good;
    for (auto& m : s.mask)
      if (m) m = 255;
    rig.expect("mask value 255 instead of 1", s.view(), Status::kOk);
  }
}

TEST_CASE("bad input: image size", "[bad_input]") {
  Rig rig;
  // The adapter checks the size before it reads a pixel: a small buffer
  // stands behind every oversize image here.
  Synthetic small = rig.good;
  auto sized = [&](int w, int h) {
    hbeo::View v = small.view();
    v.image.width = w;
    v.image.height = h;
    return v;
  };
  rig.expect("width 1281 (above the adapter bound 1280x1024)", sized(1281, 10), Status::kSizeTooLarge);
  rig.expect("height 1025", sized(10, 1025), Status::kSizeTooLarge);
  rig.expect("2^30 x 2^30", sized(1 << 30, 1 << 30), Status::kSizeTooLarge);
  rig.expect("width 0", sized(0, 60), Status::kInvalidArgument);
  rig.expect("height 0", sized(80, 0), Status::kInvalidArgument);
  rig.expect("width -3", sized(-3, 60), Status::kInvalidArgument);
  rig.expect("height INT_MIN", sized(80, std::numeric_limits<int>::min()), Status::kInvalidArgument);
  {
    // Exactly at the bound: accepted.
    Synthetic s(1280, 1024, 600, 500, 660, 540);
    rig.expect("1280x1024 (the bound itself)", s.view(), Status::kOk);
  }
  // DepthImage has no stride (row-major, stride = width, adapter.h), so
  // "stride below width" cannot be expressed.
}

TEST_CASE("bad input: camera", "[bad_input]") {
  Rig rig;
  struct {
    const char* row;
    float fx, fy, cx, cy;
    int ortho;
    Status want;
  } rows[] = {
      {"fx = 0", 0.0f, 525.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fx < 0", -525.0f, 525.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fy = 0", 525.0f, 0.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fy < 0", 525.0f, -1.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fx NaN", kNaN, 525.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fx +inf", kInf, 525.0f, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fy NaN", 525.0f, kNaN, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fy +inf", 525.0f, kInf, 40.0f, 30.0f, 0, Status::kInvalidArgument},
      {"fx = 1e-30 (tiny)", 1e-30f, 525.0f, 40.0f, 30.0f, 0, Status::kOk},
      {"fx = fy = 1e6", 1e6f, 1e6f, 40.0f, 30.0f, 0, Status::kOk},
      {"orthographic, fx = fy = 1e-30", 1e-30f, 1e-30f, 0.0f, 0.0f, 1, Status::kOk},
      {"orthographic, fx = 0", 0.0f, 0.0f, 0.0f, 0.0f, 1, Status::kInvalidArgument},
      {"orthographic, fx NaN", kNaN, kNaN, 0.0f, 0.0f, 1, Status::kInvalidArgument},
      {"orthographic flag 2 (neither 0 nor 1)", 525.0f, 525.0f, 40.0f, 30.0f, 2, Status::kInvalidArgument},
      {"cx NaN", 525.0f, 525.0f, kNaN, 30.0f, 0, Status::kInvalidArgument},
      {"cy +inf", 525.0f, 525.0f, 40.0f, kInf, 0, Status::kInvalidArgument},
      {"principal point far outside, cx = 1e4 px", 525.0f, 525.0f, 1e4f, 30.0f, 0, Status::kOk},
      {"principal point far outside, cx = cy = -1e30 px", 525.0f, 525.0f, -1e30f, -1e30f, 0, Status::kOk},
      {"principal point far outside, cx = 3e38 px, fx = 1e-3", 1e-3f, 1e-3f, 3e38f, 30.0f, 0, Status::kOk},
      {"principal point far outside, cx = 3e38 px", 525.0f, 525.0f, 3e38f, 30.0f, 0, Status::kOk},
  };
  for (const auto& row : rows) {
    hbeo::View v = rig.good.view();
    v.camera = k::Camera{row.fx, row.fy, row.cx, row.cy, row.ortho};
    rig.expect(row.row, v, row.want);
  }
}

TEST_CASE("bad input: step budget and deadline", "[bad_input]") {
  Rig rig;
  const hbeo::View v = rig.good.view();
  rig.expect("budget 0", v, Status::kInvalidArgument, 0);
  rig.expect("budget -1", v, Status::kInvalidArgument, -1);
  rig.expect("budget INT_MIN", v, Status::kInvalidArgument, std::numeric_limits<int>::min());
  rig.expect("budget 2^30 + 1", v, Status::kSizeTooLarge, (1 << 30) + 1);
  rig.expect("budget INT_MAX", v, Status::kSizeTooLarge, std::numeric_limits<int>::max());
  {
    // 2^30 is accepted; a deadline ends it.
    rig.prime();
    hbeo::Budget b;
    b.steps = 1 << 30;
    uint64_t ticks = 0;
    b.clock = tick_clock;
    b.clock_ctx = &ticks;
    b.deadline_ns = 6;
    hbeo::Result r;
    const Status s = rig.est.estimate(v, b, 1, &r);
    CHECK(s == Status::kDeadline);
    CHECK(r.status == Status::kDeadline);
    CHECK(r.budget == (1 << 30));
    CHECK(r.steps_done == 5);
    require_pose_ok(r);
    table_row("budget 2^30 (the largest), a deadline after 5 steps", s, rig.est.result(), rig.est.message());
  }
  {
    rig.prime();
    hbeo::Budget b;
    b.steps = 10;
    b.clock = past_clock;
    b.deadline_ns = 10;
    hbeo::Result r;
    const Status s = rig.est.estimate(v, b, 1, &r);
    CHECK(s == Status::kDeadline);
    CHECK(r.status == Status::kNoCandidate);
    CHECK(r.steps_done == 0);
    CHECK(r.n_top == 0);
    CHECK(rig.est.result().status == Status::kNoCandidate);
    // The frame is there: stepping on gives a pose.
    REQUIRE(rig.est.step() == Status::kOk);
    CHECK(rig.est.result().status == Status::kOk);
    require_pose_ok(rig.est.result());
    table_row("a deadline already past (clock 1000, deadline 10)", s, r, rig.est.message());
  }
  {
    rig.prime();
    hbeo::Budget b;
    b.steps = 10;
    b.clock = past_clock;
    b.deadline_ns = 0;
    hbeo::Result r;
    const Status s = rig.est.estimate(v, b, 1, &r);
    CHECK(s == Status::kDeadline);
    CHECK(r.status == Status::kNoCandidate);
    CHECK(r.steps_done == 0);
    table_row("deadline 0 with a clock", s, r, rig.est.message());
  }
  {
    rig.prime();
    hbeo::Budget b;
    b.steps = 4;
    b.clock = nullptr;
    b.deadline_ns = 1;  // no clock: no deadline
    hbeo::Result r;
    const Status s = rig.est.estimate(v, b, 1, &r);
    CHECK(s == Status::kOk);
    CHECK(r.steps_done == 4);
    require_pose_ok(r);
    table_row("a deadline without a clock (ignored)", s, r, rig.est.message());
  }
  {
    rig.prime();
    hbeo::Budget b;
    b.steps = 4;
    b.clock = past_clock;
    b.deadline_ns = std::numeric_limits<uint64_t>::max();
    hbeo::Result r;
    const Status s = rig.est.estimate(v, b, 1, &r);
    CHECK(s == Status::kOk);
    CHECK(r.steps_done == 4);
    require_pose_ok(r);
    table_row("deadline UINT64_MAX", s, r, rig.est.message());
  }
}

TEST_CASE("bad input: null pointers", "[bad_input]") {
  Rig rig;
  {
    hbeo::View v = rig.good.view();
    v.image.mask = nullptr;
    rig.expect("mask null", v, Status::kInvalidArgument);
    v = rig.good.view();
    v.image.depth_m = nullptr;
    rig.expect("depth_m and depth_mm both null", v, Status::kInvalidArgument);
    std::vector<uint16_t> mm(rig.good.depth.size(), 1500);
    v = rig.good.view();
    v.image.depth_mm = mm.data();
    rig.expect("depth_m and depth_mm both set", v, Status::kInvalidArgument);
  }
  {
    // A clock function with a null context is the caller's business; a null
    // clock means no deadline (above).
    hbeo::Estimator e;
    Arena a(model::kArenaBytes);
    Status s = e.init(nullptr, model::kArenaBytes, &model::kModel);
    CHECK(s == Status::kInvalidArgument);
    CHECK(e.result().status == Status::kNotReady);
    table_row("arena null (init)", s, e.result(), e.message());
    CHECK(e.begin(rig.good.view(), 1, 3) == Status::kNotReady);
    s = e.init(a.base, a.size, nullptr);
    CHECK(s == Status::kInvalidArgument);
    table_row("model null (init)", s, e.result(), e.message());
    CHECK(e.begin(rig.good.view(), 1, 3) == Status::kNotReady);
    CHECK(e.step() == Status::kNotReady);
    CHECK(e.result().status == Status::kNotReady);
  }
}

TEST_CASE("bad input: arena", "[bad_input]") {
  Arena a(model::kArenaBytes + 128);
  Synthetic good(80, 60, 20, 15, 50, 40);
  hbeo::Estimator e;
  for (std::size_t off : {std::size_t(1), std::size_t(8), std::size_t(32)}) {
    const Status s = e.init(a.base + off, model::kArenaBytes, &model::kModel);
    CHECK(s == Status::kInvalidArgument);
    if (off == 8) table_row("arena misaligned (base + 8)", s, e.result(), e.message());
  }
  Status s = e.init(a.base, model::kArenaBytes - 1, &model::kModel);
  CHECK(s == Status::kScratchTooSmall);
  table_row("arena one byte too small", s, e.result(), e.message());
  s = e.init(a.base, 0, &model::kModel);
  CHECK(s == Status::kScratchTooSmall);
  table_row("arena size 0", s, e.result(), e.message());
  CHECK(e.begin(good.view(), 1, 3) == Status::kNotReady);
  CHECK(e.result().status == Status::kNotReady);

  // A working estimator given a bad arena by a second init forgets its pose.
  REQUIRE(e.init(a.base, model::kArenaBytes, &model::kModel) == Status::kOk);
  hbeo::Result r;
  REQUIRE(e.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kOk);
  s = e.init(a.base + 8, model::kArenaBytes, &model::kModel);
  table_row("re-init of a working estimator with a misaligned arena", s, e.result(), e.message());
  CHECK(s == Status::kInvalidArgument);
  CHECK(e.result().status == Status::kNotReady);
  CHECK(e.result().n_top == 0);
  CHECK(e.step() == Status::kNotReady);
  CHECK(e.begin(good.view(), 1, 3) == Status::kNotReady);
  CHECK(a.guard_intact());
}

TEST_CASE("bad input: a model descriptor that fails validation", "[bad_input]") {
  Arena a(model::kArenaBytes * 2);
  Synthetic good(80, 60, 20, 15, 50, 40);
  hbeo::Estimator e;
  hbeo::ModelDesc m = model::kModel;  // a copy of the default, one field broken
  m.shape_dim = 0;
  Status s = e.init(a.base, a.size, &m);
  table_row("model descriptor: default copy with shape_dim = 0", s, e.result(), e.message());
  CHECK(s == Status::kBadModel);
  CHECK(std::strlen(e.message()) > 5);
  CHECK(e.begin(good.view(), 1, 3) == Status::kNotReady);
  CHECK(e.result().status == Status::kNotReady);
  m = model::kModel;
  m.mdn_var_eps = kNaN;
  s = e.init(a.base, a.size, &m);
  INFO("mdn_var_eps NaN: " << sname(s) << " " << e.message());
  CHECK(s == Status::kBadModel);
  table_row("model descriptor: default copy with mdn_var_eps = NaN", s, e.result(), e.message());
  m = model::kModel;
  m.shape_threshold = kInf;
  s = e.init(a.base, a.size, &m);
  INFO("shape_threshold inf: " << sname(s) << " " << e.message());
  CHECK(s == Status::kBadModel);
  table_row("model descriptor: default copy with shape_threshold = +inf", s, e.result(), e.message());
}

TEST_CASE("bad input: an object of a class the model gives no pose for", "[bad_input]") {
  // A default copy that marks the good view's own class (found by a first
  // estimate with every class), after a good view on the same estimator.
  Synthetic good(80, 60, 20, 15, 50, 40);
  Arena a(model::kArenaBytes);
  hbeo::Estimator e;
  hbeo::Options all = hbeo::Options::paper();
  all.pose_classes_only = false;
  REQUIRE(e.init(a.base, a.size, &model::kModel, all) == Status::kOk);
  hbeo::Result r;
  REQUIRE(e.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kOk);
  hbeo::ModelDesc m = model::kModel;
  m.no_pose_classes = 1u << r.class_id;
  REQUIRE(e.init(a.base, a.size, &m) == Status::kOk);
  REQUIRE(e.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kPoseUnsupported);
  table_row("a class the model gives no pose for (default copy marking the view's class)", Status::kPoseUnsupported,
            e.result(), e.message());
  require_no_pose(r, Status::kPoseUnsupported);
  require_no_pose(e.result(), Status::kPoseUnsupported);
  CHECK(r.class_id >= 0);
  CHECK(e.step() == Status::kNotReady);
  CHECK(e.run() == Status::kNotReady);
  require_no_pose(e.result(), Status::kPoseUnsupported);
}

TEST_CASE("bad input: call order", "[bad_input]") {
  Synthetic good(80, 60, 20, 15, 50, 40);
  Arena a(model::kArenaBytes);
  hbeo::Estimator e;
  Status s = e.step();
  CHECK(s == Status::kNotReady);
  table_row("step() before init()", s, e.result(), e.message());
  REQUIRE(e.init(a.base, a.size, &model::kModel) == Status::kOk);
  s = e.step();
  CHECK(s == Status::kNotReady);
  CHECK(e.result().status == Status::kNotReady);
  CHECK(e.result().n_top == 0);
  table_row("step() after init(), before begin()", s, e.result(), e.message());
  CHECK(e.run() == Status::kNotReady);

  // A good estimate, then a failed begin(): step() refuses, result() holds no
  // pose (not the previous frame's).
  hbeo::Result r;
  REQUIRE(e.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kOk);
  Synthetic bad = good;
  bad.depth[kInside] = kNaN;
  CHECK(e.begin(bad.view(), 1, 3) == Status::kBadDepth);
  s = e.step();
  CHECK(s == Status::kNotReady);
  require_no_pose(e.result(), Status::kBadDepth);
  table_row("step() after a failed begin() (NaN depth)", s, e.result(), e.message());

  // Budget spent (the default options: then the selection phase, one step
  // per exemplar tried from the model's shape library, or the completion
  // phase, one step per top candidate, and the refinement's moves):
  // kBudgetExhausted, the result still holds its pose.
  REQUIRE(e.options().completion);
  REQUIRE(e.options().refine_steps > 0);
  REQUIRE(e.begin(good.view(), 1, 2) == Status::kOk);
  CHECK(e.result().status == Status::kNoCandidate);  // begun, no step yet
  REQUIRE(e.step() == Status::kOk);
  REQUIRE(e.step() == Status::kOk);
  int phase = 0;
  while ((s = e.step()) == Status::kOk &&
         phase <= hbeo::kMaxTopK + hbeo::kMaxRetrievalCandidates + hbeo::kMaxRefineSteps) {
    ++phase;
    require_pose_ok(e.result());
  }
  CHECK(e.result().completion_steps == (e.result().exemplar >= 0 ? 0 : e.result().n_top));
  CHECK(phase == e.result().retrieval_steps + e.result().completion_steps + e.options().refine_steps);
  CHECK(e.result().refine_steps == e.options().refine_steps);
  CHECK(s == Status::kBudgetExhausted);
  CHECK(e.result().status == Status::kOk);
  require_pose_ok(e.result());
  table_row("step() after the budget is spent", s, e.result(), e.message());
}

TEST_CASE("bad input: the same view twice gives the same bits", "[bad_input]") {
  Rig rig;
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  hbeo::Result a, b;
  REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{20}, 3, &a) == Status::kOk);
  // Something else in between, a failure too.
  Synthetic bad = rig.good;
  bad.depth[kInside] = -1.0f;
  CHECK(rig.est.estimate(bad.view(), hbeo::Budget{5}, 9, &b) == Status::kBadDepth);
  REQUIRE(rig.est.estimate(rig.good.view(), hbeo::Budget{5}, 9, &b) == Status::kOk);
  REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{20}, 3, &b) == Status::kOk);
  require_pose_ok(a);
  CHECK(hbeo::result_hash(a) == hbeo::result_hash(b));
  CHECK(std::memcmp(&a.map, &b.map, sizeof a.map) == 0);
  table_row("the same view twice (car frame, N = 20, seed 3; other views between)", Status::kOk, b,
            "same result_hash");
}

TEST_CASE("bad input: two interleaved estimators give the bits each gives alone", "[bad_input]") {
  Frame f1, f2;
  REQUIRE(load_frame(kFrameNames[0], &f1));
  REQUIRE(load_frame(kFrameNames[3], &f2));
  hbeo::Options o2 = hbeo::Options::paper();
  o2.mirror_tta = true;
  o2.depth_residual = true;
  const int N = 12;
  uint64_t alone1, alone2;
  {
    Rig r1, r2(o2);
    hbeo::Result r;
    REQUIRE(r1.est.estimate(f1.view(), hbeo::Budget{N}, 4, &r) == Status::kOk);
    alone1 = hbeo::result_hash(r);
    REQUIRE(r2.est.estimate(f2.view(), hbeo::Budget{N}, 5, &r) == Status::kOk);
    alone2 = hbeo::result_hash(r);
  }
  Rig a, b(o2);
  REQUIRE(a.est.begin(f1.view(), 4, N) == Status::kOk);
  REQUIRE(b.est.begin(f2.view(), 5, N) == Status::kOk);
  for (int i = 0; i < N; ++i) {
    REQUIRE(b.est.step() == Status::kOk);
    REQUIRE(a.est.step() == Status::kOk);
  }
  require_pose_ok(a.est.result());
  require_pose_ok(b.est.result());
  CHECK(hbeo::result_hash(a.est.result()) == alone1);
  CHECK(hbeo::result_hash(b.est.result()) == alone2);
  CHECK(a.arena.guard_intact());
  CHECK(b.arena.guard_intact());
  table_row("two estimators interleaved step by step (airplane plain, sofa mirror + depth)", Status::kOk,
            a.est.result(), "same result_hash as each alone");
}

TEST_CASE("bad input: every option on the bad views that pass", "[bad_input]") {
  // The views the adapter accepts although they are odd, through every mode
  // and option: each kOk result holds a valid pose.
  std::vector<Synthetic> views;
  views.emplace_back(80, 60, 10, 10, 11, 11);   // 2x2
  views.emplace_back(80, 60, 0, 0, 79, 59);     // full frame
  views.emplace_back(80, 60, 50, 30, 79, 59);   // border
  {
    Synthetic s(80, 60, 20, 15, 50, 40);
    s.depth[kInside] = 1e30f;
    views.push_back(s);
    for (std::size_t i = 0; i < s.depth.size(); ++i)
      if (s.mask[i]) s.depth[i] = 1e30f;
    views.push_back(s);
  }
  struct Cam {
    float f, cx, cy;
    int ortho;
  } cams[] = {{525, 40, 30, 0},     {525, -1e30f, -1e30f, 0}, {525, 3e38f, 30, 0}, {1e-30f, 40, 30, 0},
              {1e6f, 40, 30, 0},    {100, 0, 0, 1},           {1e-3f, 0, 0, 1},    {1e20f, 0, 0, 1}};
  int checked = 0;
  for (int mode = 0; mode < 4; ++mode)
    for (int opt = 0; opt < 6; ++opt) {
      hbeo::Options o = hbeo::Options::paper();
      o.mode = hbeo::Mode(mode);
      o.depth_residual = opt & 1;
      o.perspective = (opt & 2) != 0;
      o.rectify = opt >= 4;
      o.mirror_tta = opt == 3 && o.mode != hbeo::Mode::kUniformSdf;
      Rig rig(o);
      for (std::size_t vi = 0; vi < views.size(); ++vi)
        for (const Cam& c : cams) {
          const Synthetic& s = views[vi];
          hbeo::View v = s.view();
          v.camera.cx = c.cx;
          v.camera.cy = c.cy;
          v.camera.orthographic = c.ortho;
          v.camera.fx = v.camera.fy = c.f;
          hbeo::Result r;
          const Status st = rig.est.estimate(v, hbeo::Budget{4}, 2, &r);
          INFO("view " << vi << " mode " << mode << " opt " << opt << " f " << c.f << " cx " << c.cx << " ortho " << c.ortho << ": "
                       << sname(st) << " " << rig.est.message());
          CHECK((st == Status::kOk || st == Status::kInvalidArgument || st == Status::kBadModel ||
                 st == Status::kNoCandidate));
          if (st == Status::kOk) {
            ++checked;
            CHECK(r.status == Status::kOk);
            require_pose_ok(r);
          } else if (st == Status::kNoCandidate) {
            // Steps ran, but no candidate could be scored or none gave a
            // finite rotation: the result says it holds no pose.
            CHECK(r.status == Status::kNoCandidate);
            CHECK(r.steps_done > 0);
          } else {
            require_no_pose(r, st);
          }
        }
    }
  CHECK(checked > 100);
}

// ---- Rows that once showed a bug (estimate() returned kOk without a pose;
// a null result pointer left the last pose in result()), kept as regressions.

// Was a bug: estimate() and run() returned kOk while the result's status was
// kNoCandidate (no scored candidate; map pose all zeros). A controller that
// checks the returned status (the firmware demo does) uses that pose. A kOk
// return should mean a pose. Inputs (the 80x60 synthetic rectangle view,
// float metres, mask [20, 50] x [15, 40], depth 1.5 + 0.001 (x + y)):
//   1. pinhole fx = fy = 3e38, cx 40, cy 30, default options;
//   2. pixel (35, 30) at 1e30 m, orthographic fx = fy = 100, any mode;
//   3. pixel (35, 30) at 1e30 m, pinhole fx = fy = 525, Options::perspective.
TEST_CASE("bad input: estimate() returns kOk only with a pose (fx = fy = 3e38)", "[bad_input]") {
  Rig rig;
  hbeo::View v = rig.good.view();
  v.camera = k::Camera{3e38f, 3e38f, 40.0f, 30.0f, 0};
  rig.prime();
  hbeo::Result r;
  const Status s = rig.est.estimate(v, hbeo::Budget{3}, 1, &r);
  INFO("returned " << sname(s) << ", result " << sname(r.status) << ", n_top " << r.n_top << " ("
                   << rig.est.message() << ")");
  table_row("fx = fy = 3e38 (pinhole)", s, rig.est.result(), rig.est.message());
  CHECK((s != Status::kOk || r.status == Status::kOk));
  require_pose_ok(r);
  // The same through begin() + run().
  if (rig.est.begin(v, 1, 3) == Status::kOk) {
    const Status sr = rig.est.run();
    CHECK((sr != Status::kOk || rig.est.result().status == Status::kOk));
  }
  Synthetic huge = rig.good;
  huge.depth[kInside] = 1e30f;
  for (int mode = 0; mode < 4; ++mode) {
    hbeo::Options o = hbeo::Options::paper();
    o.mode = hbeo::Mode(mode);
    Rig ro(o);
    hbeo::View w = huge.view();
    w.camera = k::Camera{100.0f, 100.0f, 0.0f, 0.0f, 1};
    const Status so = ro.est.estimate(w, hbeo::Budget{3}, 2, &r);
    INFO("1e30 pixel, orthographic, mode " << mode << ": returned " << sname(so) << ", result "
                                           << sname(r.status));
    CHECK((so != Status::kOk || r.status == Status::kOk));
    if (mode == 0) table_row("one pixel 1e30 m, orthographic fx = 100", so, r, ro.est.message());
  }
  hbeo::Options op = hbeo::Options::paper();
  op.perspective = true;
  Rig rp(op);
  const Status sp = rp.est.estimate(huge.view(), hbeo::Budget{3}, 2, &r);
  INFO("1e30 pixel, pinhole, perspective: returned " << sname(sp) << ", result " << sname(r.status));
  CHECK((sp != Status::kOk || r.status == Status::kOk));
  table_row("one pixel 1e30 m, pinhole, Options::perspective", sp, r, rp.est.message());
}

// BUG (stale pose): estimate(view, budget, seed, nullptr) returns
// kInvalidArgument without touching the estimator, so result() still holds
// the previous frame's pose with status kOk although the call for this frame
// failed. A failed estimate() should leave result() without a pose, as a
// failed begin() does.
TEST_CASE("bad input: a failed estimate() with a null result leaves no stale pose", "[bad_input]") {
  Rig rig;
  rig.prime();
  const Status s = rig.est.estimate(rig.good.view(), hbeo::Budget{3}, 1, nullptr);
  table_row("result pointer null (estimate)", s, rig.est.result(),
            rig.est.message());
  CHECK(s == Status::kInvalidArgument);
  CHECK(std::strlen(rig.est.message()) > 5);
  CHECK(rig.est.result().status != Status::kOk);
  CHECK(rig.est.result().n_top == 0);
}
