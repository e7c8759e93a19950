// Shape-completion re-ranking (Options::completion): it only permutes the
// top k, by the residual, with the same bits on every run and no heap use;
// default options leave every candidate's completion unset.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "hbeo/kernels/so3.h"
#include "runtime_test_util.h"

// The malloc interposer, as alloc_test's, except under a sanitizer (which
// owns malloc; scripts/test --sanitize): there the count stays 0.
#if defined(__SANITIZE_ADDRESS__)
#define HBEO_TEST_NO_INTERPOSER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HBEO_TEST_NO_INTERPOSER 1
#endif
#endif

namespace {
volatile bool g_counting = false;
volatile long g_calls = 0;
}  // namespace

#if !defined(HBEO_TEST_NO_INTERPOSER)
extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
}
extern "C" void* malloc(std::size_t n) {
  if (g_counting) g_calls = g_calls + 1;
  return __libc_malloc(n);
}
extern "C" void free(void* p) {
  if (p != nullptr && g_counting) g_calls = g_calls + 1;
  __libc_free(p);
}
#endif

using namespace rt_test;

namespace {

hbeo::Options completion_options() {
  hbeo::Options o = hbeo::Options::paper();
  o.top_k = 16;
  o.completion = true;
  return o;
}

}  // namespace

TEST_CASE("completion re-ranks the top k by its residual and keeps its candidates") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m)), b(hbeo::arena_bytes(m));
  hbeo::Estimator with, without;
  hbeo::Options plain = completion_options();
  plain.completion = false;
  REQUIRE(with.init(a.base, a.size, &m, completion_options()) == hbeo::Status::kOk);
  REQUIRE(without.init(b.base, b.size, &m, plain) == hbeo::Status::kOk);
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    hbeo::Result rw, ro;
    REQUIRE(with.estimate(f.view(), hbeo::Budget{100}, 1, &rw) == hbeo::Status::kOk);
    REQUIRE(without.estimate(f.view(), hbeo::Budget{100}, 1, &ro) == hbeo::Status::kOk);
    INFO(name);
    REQUIRE(rw.n_top == ro.n_top);
    REQUIRE(rw.n_top == 16);
    std::vector<int> sw, so;
    for (int i = 0; i < rw.n_top; ++i) {
      sw.push_back(rw.top[i].step);
      so.push_back(ro.top[i].step);
      CHECK(ro.top[i].completion == -1.0f);
      CHECK(rw.top[i].completion >= 0.0f);
      CHECK(std::isfinite(rw.top[i].completion));
      if (i > 0) CHECK(rw.top[i - 1].completion <= rw.top[i].completion);
    }
    std::sort(sw.begin(), sw.end());
    std::sort(so.begin(), so.end());
    CHECK(sw == so);
    // The MAP is the lowest residual's candidate; the MLE is untouched.
    float R[9];
    hbeo::kernels::so3_exp(rw.top[0].r_crop, R);
    float Rm[9];
    hbeo::kernels::so3_mul(rw.ray_R, R, Rm);
    for (int i = 0; i < 9; ++i) CHECK(Rm[i] == Approx(rw.map.R[i]).margin(1e-5));
    CHECK(std::memcmp(&rw.mle, &ro.mle, sizeof rw.mle) == 0);
  }
  CHECK(a.guard_intact());
}

TEST_CASE("completion reads the rectified crop, also beside the perspective verifier") {
  // With Options::rectify the network and the completion read the rectified
  // crop; the perspective verifier compares against the adapter's keystoned
  // one, which the completion's orthographic back-projection does not model.
  // The network's draws are the same in both runs, so a step in both top
  // lists is the same pose and gets the same residual, up to the rounding of
  // the incremental solve (each run chains its own top list from its own
  // MAP, completion_order).
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m)), b(hbeo::arena_bytes(m));
  hbeo::Estimator rect, rect_persp;
  hbeo::Options o = completion_options();
  o.rectify = true;
  hbeo::Options op = o;
  op.perspective = true;
  REQUIRE(rect.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
  REQUIRE(rect_persp.init(b.base, b.size, &m, op) == hbeo::Status::kOk);
  int shared = 0;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    if (f.view().camera.orthographic != 0) continue;
    hbeo::Result r1, r2;
    REQUIRE(rect.estimate(f.view(), hbeo::Budget{100}, 1, &r1) == hbeo::Status::kOk);
    REQUIRE(rect_persp.estimate(f.view(), hbeo::Budget{100}, 1, &r2) == hbeo::Status::kOk);
    INFO(name);
    for (int i = 0; i < r1.n_top; ++i)
      for (int j = 0; j < r2.n_top; ++j)
        if (r1.top[i].step == r2.top[j].step) {
          REQUIRE(std::memcmp(r1.top[i].r_crop, r2.top[j].r_crop, sizeof r1.top[i].r_crop) == 0);
          CHECK(r1.top[i].completion == Approx(r2.top[j].completion).epsilon(1e-4));
          ++shared;
        }
  }
  CHECK(shared >= 8);
}

TEST_CASE("completion gives the same bits on every run and allocates nothing") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &m, completion_options()) == hbeo::Status::kOk);
  Frame f;
  REQUIRE(load_frame(kFrameNames[3], &f));
  hbeo::Result r1, r2;
  g_calls = 0;
  g_counting = true;
  const hbeo::Status s1 = est.estimate(f.view(), hbeo::Budget{60}, 7, &r1);
  const hbeo::Status s2 = est.estimate(f.view(), hbeo::Budget{60}, 7, &r2);
  g_counting = false;
  CHECK(g_calls == 0);
  REQUIRE(s1 == hbeo::Status::kOk);
  REQUIRE(s2 == hbeo::Status::kOk);
  CHECK(hbeo::result_hash(r1) == hbeo::result_hash(r2));
  for (int i = 0; i < r1.n_top; ++i) CHECK(r1.top[i].completion == r2.top[i].completion);
}

TEST_CASE("completion options are checked at init") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  hbeo::Options o = completion_options();
  o.completion_lambda = 0.0f;
  CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kInvalidArgument);
  o = completion_options();
  o.completion_weight = -1.0f;
  CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kInvalidArgument);
  o = completion_options();
  o.mode = hbeo::Mode::kLikelihood;  // nothing rendered to re-rank: dropped
  CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
  CHECK(!est.options().completion);
  o = completion_options();
  o.completion_weight = 0.5f;
  CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
}

// Golden: the four committed frames, N = 100, seed 1, top 16 with
// completion (default lambda): result_hash with every top candidate's
// residual bits folded in. The same on scalar, SSE2 and AVX2 kernels and
// with the completion kernel built at -O0 or -O3 -mavx2 (x86-64), and on
// aarch64 under qemu (2026-12-18). Regenerated for the stage-11 and the
// stage-12 models (the runtime unchanged; scalar, SSE2, AVX2 and AVX-512
// agree).
TEST_CASE("completion golden runs on the committed frames") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &m, completion_options()) == hbeo::Status::kOk);
  const uint64_t golden[4] = {0x369903a32e5196acull, 0xf4cac72f11d70481ull, 0x4675d50bfdbe6b25ull,
                              0x2b1fec83ffb793e0ull};
  for (int f = 0; f < 4; ++f) {
    Frame fr;
    REQUIRE(load_frame(kFrameNames[f], &fr));
    hbeo::Result r;
    REQUIRE(est.estimate(fr.view(), hbeo::Budget{100}, 1, &r) == hbeo::Status::kOk);
    uint64_t h = hbeo::result_hash(r);
    for (int i = 0; i < r.n_top; ++i) {
      uint32_t b;
      std::memcpy(&b, &r.top[i].completion, 4);
      h = (h ^ b) * 0x100000001b3ull;
    }
    INFO(kFrameNames[f] << " hash " << std::hex << h);
    CHECK(h == golden[f]);
  }
}

// The completion phase is part of the anytime loop: after the budget's
// sampling steps, one step() per top candidate; the result keeps the
// posterior's order until the last one, and a deadline inside the phase ends
// it there (kDeadline, the posterior's answer).

TEST_CASE("completion phase: one step per top candidate, checked against the deadline") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m));
  Frame fr;
  REQUIRE(load_frame(kFrameNames[1], &fr));
  const int N = 20;
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &m, completion_options()) == hbeo::Status::kOk);
  hbeo::Result whole;
  REQUIRE(est.estimate(fr.view(), hbeo::Budget{N}, 3, &whole) == hbeo::Status::kOk);
  REQUIRE(whole.n_top == 16);
  CHECK(whole.completion_steps == whole.n_top);

  // Step by step: the sampling steps, then n_top completion steps.
  REQUIRE(est.begin(fr.view(), 3, N) == hbeo::Status::kOk);
  for (int i = 0; i < N; ++i) REQUIRE(est.step() == hbeo::Status::kOk);
  const hbeo::Result posterior = est.result();
  CHECK(posterior.status == hbeo::Status::kOk);
  CHECK(posterior.completion_steps == 0);
  for (int i = 0; i < posterior.n_top; ++i) CHECK(posterior.top[i].completion == -1.0f);
  int phase = 0;
  hbeo::Candidate c;
  while (est.step(&c) == hbeo::Status::kOk) {
    ++phase;
    CHECK(c.completion >= 0.0f);
    CHECK(est.result().completion_steps == phase);
    if (phase < posterior.n_top) CHECK(hbeo::result_hash(est.result()) == hbeo::result_hash(posterior));
    REQUIRE(phase <= hbeo::kMaxTopK);
  }
  CHECK(phase == posterior.n_top);
  CHECK(hbeo::result_hash(est.result()) == hbeo::result_hash(whole));
  CHECK(est.step() == hbeo::Status::kBudgetExhausted);

  // A deadline after 3 completion steps: the clock is read before each.
  for (int done : {0, 3, 15}) {
    CountingClock clock;
    hbeo::Result r;
    INFO("completion steps before the deadline: " << done);
    CHECK(est.estimate(fr.view(), clock.budget(N, uint64_t(N + done + 1)), 3, &r) == hbeo::Status::kDeadline);
    CHECK(r.status == hbeo::Status::kDeadline);
    CHECK(r.steps_done == N);
    CHECK(r.completion_steps == done);
    CHECK(std::memcmp(&r.map, &posterior.map, sizeof r.map) == 0);
    CHECK(clock.reads == uint64_t(N + done + 1));
  }
}

// The completion weight's penalty, shared by the re-ranking, the re-scored
// MAP and the refinement's moves (pipeline.h).
TEST_CASE("completion_penalise: weight times residual, only where there is a residual") {
  hbeo::Completion off, on;
  on.enabled = off.enabled = true;
  on.weight = 0.5f;
  hbeo::Candidate c{};
  c.log_post = -3.0f;
  c.completion = 2.0f;
  hbeo::Candidate x = c;
  hbeo::completion_penalise(off, &x);
  CHECK(x.log_post == -3.0f);  // weight 0: ranked by the residual alone, ln posterior kept
  hbeo::completion_penalise(on, &x);
  CHECK(x.log_post == -4.0f);
  x = c;
  x.completion = -1.0f;  // not computed
  hbeo::completion_penalise(on, &x);
  CHECK(x.log_post == -3.0f);
  x = c;
  x.completion = __builtin_inff();  // a failed completion ranks last
  hbeo::completion_penalise(on, &x);
  CHECK(x.log_post == -__builtin_inff());
}
