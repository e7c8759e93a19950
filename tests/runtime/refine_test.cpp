// Local refinement (Options::refine_steps, runtime/src/refine.cpp): the
// compass moves themselves, and the phase in the anytime loop: after the
// sampling steps (and the completion), one move per step, the MAP's ln
// posterior never lower, the MLE and the samples untouched, the deadline
// read before each move, the same bits on every run.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "hbeo/kernels/rng.h"
#include "hbeo/kernels/so3.h"
#include "hbeo/pipeline.h"
#include "runtime_test_util.h"

using namespace rt_test;
namespace hk = hbeo::kernels;

namespace {

hbeo::Options refine_options(int steps) {
  hbeo::Options o = hbeo::Options::paper();
  o.refine_steps = steps;
  return o;
}

}  // namespace

TEST_CASE("refine_move turns the pose by delta about one crop-frame axis", "[refine]") {
  hbeo::Refinement f;
  hbeo::Options o = refine_options(12);
  o.refine_step_deg = 3.0f;
  REQUIRE(hbeo::compose_refinement(o, &f, nullptr) == hbeo::Status::kOk);
  hbeo::RefineState s;
  hbeo::refine_reset(f, &s);
  REQUIRE(s.delta == Approx(3.0 * M_PI / 180.0));
  for (uint32_t i = 0; i < 200; ++i) {
    float q[4], R[9], r[3];
    hk::rng_uniform_quat(5, 0, i, q);
    hk::quat_to_matrix(q, R);
    hk::so3_log(R, r);
    for (int dir = 0; dir < 6; ++dir) {
      s.dir = dir;
      float out[3], Ro[9], Rt[9], D[9];
      hbeo::refine_move(s, r, out);
      CHECK(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] <= float(M_PI * M_PI) * 1.0001f);
      hk::so3_exp(out, Ro);
      hk::so3_exp(r, R);
      CHECK(hk::so3_geodesic_deg(Ro, R) == Approx(3.0).margin(0.05));
      // Ro R^T is the move itself: a rotation about crop axis dir / 2.
      hk::so3_transpose(R, Rt);
      hk::so3_mul(Ro, Rt, D);
      float w[3];
      hk::so3_log(D, w);
      const int axis = dir / 2;
      const float sign = dir % 2 != 0 ? -1.0f : 1.0f;
      INFO("view " << i << " dir " << dir);
      CHECK(sign * w[axis] == Approx(s.delta).margin(2e-3));
      CHECK(std::fabs(w[(axis + 1) % 3]) < 2e-3f);
      CHECK(std::fabs(w[(axis + 2) % 3]) < 2e-3f);
    }
  }
}

TEST_CASE("refine_update: a gain repeats the move, six misses in a row halve the step", "[refine]") {
  hbeo::Refinement f;
  REQUIRE(hbeo::compose_refinement(refine_options(40), &f, nullptr) == hbeo::Status::kOk);
  hbeo::RefineState s;
  hbeo::refine_reset(f, &s);
  const float d0 = s.delta;
  hbeo::refine_update(&s, false);
  hbeo::refine_update(&s, false);
  CHECK(s.dir == 2);
  hbeo::refine_update(&s, true);  // the move that gained is tried again
  CHECK(s.dir == 2);
  CHECK(s.misses == 0);
  for (int i = 0; i < 5; ++i) hbeo::refine_update(&s, false);
  CHECK(s.delta == d0);  // five misses since the gain
  hbeo::refine_update(&s, false);
  CHECK(s.delta == d0 * 0.5f);
  CHECK(s.misses == 0);
  CHECK(s.dir == 2);  // six moves on: the same one again
  CHECK(s.done == 9);
}

TEST_CASE("refinement options are checked at init", "[refine]") {
  const auto& m = model::kModel;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  for (int bad : {-1, hbeo::kMaxRefineSteps + 1}) {
    INFO("refine_steps " << bad);
    CHECK(est.init(a.base, a.size, &m, refine_options(bad)) == hbeo::Status::kInvalidArgument);
  }
  for (float bad : {0.0f, -1.0f, 46.0f, std::nanf("")}) {
    hbeo::Options o = refine_options(8);
    o.refine_step_deg = bad;
    INFO("refine_step_deg " << bad);
    CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kInvalidArgument);
    CHECK(std::strstr(est.message(), "refine_step_deg") != nullptr);
  }
  // Nothing rendered to refine against: dropped, as the completion is.
  hbeo::Options o = refine_options(8);
  o.mode = hbeo::Mode::kLikelihood;
  CHECK(est.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
  CHECK(est.options().refine_steps == 0);
  CHECK(est.init(a.base, a.size, &m, refine_options(hbeo::kMaxRefineSteps)) == hbeo::Status::kOk);
  CHECK(hbeo::Options::paper().refine_steps == 0);
}

TEST_CASE("refinement: after the samples, one move per step; the MAP only gains", "[refine]") {
  const auto& m = model::kModel;
  const int N = 30, R = 18;
  Arena a(hbeo::arena_bytes(m)), b(hbeo::arena_bytes(m));
  hbeo::Estimator with, without;
  REQUIRE(with.init(a.base, a.size, &m, refine_options(R)) == hbeo::Status::kOk);
  REQUIRE(without.init(b.base, b.size, &m, refine_options(0)) == hbeo::Status::kOk);
  int moved = 0;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    INFO(name);
    hbeo::Result plain;
    REQUIRE(without.estimate(f.view(), hbeo::Budget{N}, 2, &plain) == hbeo::Status::kOk);
    CHECK(plain.refine_steps == 0);

    REQUIRE(with.begin(f.view(), 2, N) == hbeo::Status::kOk);
    for (int i = 0; i < N; ++i) REQUIRE(with.step() == hbeo::Status::kOk);
    // The sampling steps are those of the run without refinement.
    CHECK(hbeo::result_hash(with.result()) == hbeo::result_hash(plain));
    float best = with.result().top[0].log_post;
    hbeo::Candidate c;
    for (int i = 0; i < R; ++i) {
      REQUIRE(with.step(&c) == hbeo::Status::kOk);
      const hbeo::Result& r = with.result();
      CHECK(c.step == N + i);
      CHECK(c.scored);
      CHECK(r.refine_steps == i + 1);
      CHECK(r.steps_done == N);
      CHECK(r.status == hbeo::Status::kOk);
      CHECK(r.top[0].log_post >= best);
      if (c.log_post > best) {
        // A move that gains becomes the MAP.
        CHECK(std::memcmp(r.top[0].r_crop, c.r_crop, sizeof c.r_crop) == 0);
        best = c.log_post;
      }
      // The MLE is the best-density sample, as without refinement.
      CHECK(std::memcmp(&r.mle, &plain.mle, sizeof r.mle) == 0);
      CHECK(r.mle_candidate.step == plain.mle_candidate.step);
    }
    CHECK(with.step() == hbeo::Status::kBudgetExhausted);
    const hbeo::Result& r = with.result();
    for (int i = 1; i < r.n_top; ++i)
      CHECK(std::memcmp(&r.top[i], &plain.top[i], sizeof r.top[i]) == 0);
    if (r.top[0].step >= N) {
      ++moved;
      CHECK(r.top[0].log_post > plain.top[0].log_post);
    } else {
      CHECK(std::memcmp(&r.map, &plain.map, sizeof r.map) == 0);
    }
    // run() does the same: the same bits.
    hbeo::Result whole;
    REQUIRE(with.estimate(f.view(), hbeo::Budget{N}, 2, &whole) == hbeo::Status::kOk);
    CHECK(hbeo::result_hash(whole) == hbeo::result_hash(r));
    CHECK(whole.refine_steps == R);
  }
  // The moves do find higher posteriors on real frames (not a no-op).
  CHECK(moved >= 2);
}

TEST_CASE("refinement: the deadline is read before every move", "[refine]") {
  const auto& m = model::kModel;
  const int N = 20, R = 12;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &m, refine_options(R)) == hbeo::Status::kOk);
  Frame fr;
  REQUIRE(load_frame(kFrameNames[1], &fr));
  for (int done : {0, 5, R - 1}) {
    CountingClock clock;
    hbeo::Result r;
    INFO("moves before the deadline: " << done);
    CHECK(est.estimate(fr.view(), clock.budget(N, uint64_t(N + done + 1)), 3, &r) == hbeo::Status::kDeadline);
    CHECK(r.status == hbeo::Status::kDeadline);
    CHECK(r.steps_done == N);
    CHECK(r.refine_steps == done);
    CHECK(clock.reads == uint64_t(N + done + 1));
    for (float v : r.map.r) CHECK(std::isfinite(v));
  }
  hbeo::Result r;
  CHECK(est.estimate(fr.view(), hbeo::Budget{N}, 3, &r) == hbeo::Status::kOk);
  CHECK(r.refine_steps == R);
}

TEST_CASE("refinement runs after the completion, and with a known shape without it", "[refine]") {
  const auto& m = model::kModel;
  const int N = 40, R = 12;
  Arena a(hbeo::arena_bytes(m));
  for (bool completed : {false, true}) {
    hbeo::Options o = hbeo::Options();
    o.refine_steps = R;
    o.refine_completed = completed;
    o.retrieval_candidates = 0;  // the completion phase, not the model's shape library
    hbeo::Estimator est;
    REQUIRE(est.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
    Frame fr;
    REQUIRE(load_frame(kFrameNames[2], &fr));
    INFO("refine_completed " << completed);
    REQUIRE(est.begin(fr.view(), 4, N) == hbeo::Status::kOk);
    int phase = 0;
    hbeo::Candidate c;
    while (est.step(&c) == hbeo::Status::kOk) {
      ++phase;
      const hbeo::Result& r = est.result();
      if (phase <= N) {
        CHECK(r.refine_steps == 0);
      } else if (phase <= N + r.n_top) {
        CHECK(r.refine_steps == 0);  // the completion first
        CHECK(c.completion >= 0.0f);
      } else {
        CHECK(r.completion_steps == r.n_top);
        CHECK(c.step >= N);
      }
      REQUIRE(phase <= N + hbeo::kMaxTopK + R);
    }
    const hbeo::Result r = est.result();
    CHECK(phase == N + r.n_top + R);
    CHECK(r.refine_steps == R);
    CHECK(r.status == hbeo::Status::kOk);
    // The same bits from run(), twice.
    hbeo::Result r1, r2;
    REQUIRE(est.estimate(fr.view(), hbeo::Budget{N}, 4, &r1) == hbeo::Status::kOk);
    REQUIRE(est.estimate(fr.view(), hbeo::Budget{N}, 4, &r2) == hbeo::Status::kOk);
    CHECK(hbeo::result_hash(r1) == hbeo::result_hash(r));
    CHECK(hbeo::result_hash(r2) == hbeo::result_hash(r));

    // A known shape: no completion, the refinement still runs.
    hk::VoxelGrid known;
    REQUIRE(est.begin(fr.view(), 4, N) == hbeo::Status::kOk);
    known = *est.frame().shape;
    REQUIRE(est.begin(fr.view(), 4, N, &known) == hbeo::Status::kOk);
    REQUIRE(est.run() == hbeo::Status::kOk);
    CHECK(est.result().completion_steps == 0);
    CHECK(est.result().refine_steps == R);
  }
}
