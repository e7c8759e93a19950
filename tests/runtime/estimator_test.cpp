// hbeo::Estimator on the generated default model: arena exactness,
// determinism across kernel variants, the anytime property, modes, and a
// clear Status for every bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "codegen.h"
#include "common/pose_check.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/sdf.h"
#include "hbeo/kernels/so3.h"
#include "runtime_test_util.h"

using namespace rt_test;
using hbeo::Status;
namespace k = hbeo::kernels;

namespace {

struct Rig {
  Arena arena{model::kArenaBytes};
  hbeo::Estimator est;
  explicit Rig(const hbeo::Options& o = hbeo::Options::paper(), const hbeo::ModelDesc* m = &model::kModel) {
    REQUIRE(est.init(arena.base, arena.size, m, o) == Status::kOk);
  }
};

uint64_t run_hash(hbeo::Estimator& est, const hbeo::View& v, int budget, uint64_t seed) {
  hbeo::Result r;
  hbeo::Budget b;
  b.steps = budget;
  REQUIRE(est.estimate(v, b, seed, &r) == Status::kOk);
  return hbeo::result_hash(r);
}

uint64_t fake_clock(void* ctx) { return ++*static_cast<uint64_t*>(ctx); }

}  // namespace

TEST_CASE("codegen's arena size is exact") {
  CHECK(hbeo::arena_bytes(model::kModel) == model::kArenaBytes);
  Arena a(model::kArenaBytes);
  hbeo::Estimator est;
  CHECK(est.init(a.base, model::kArenaBytes - 1, &model::kModel) == Status::kScratchTooSmall);
  CHECK(std::strlen(est.message()) > 0);
  CHECK(est.init(a.base, 0, &model::kModel) == Status::kScratchTooSmall);
  REQUIRE(est.init(a.base, model::kArenaBytes, &model::kModel) == Status::kOk);
  CHECK(est.arena_used() == model::kArenaBytes);
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  for (uint64_t seed = 1; seed <= 3; ++seed) run_hash(est, f.view(), 20, seed);
  CHECK(a.guard_intact());  // nothing written past the arena
  CHECK(est.init(a.base + 8, model::kArenaBytes, &model::kModel) == Status::kInvalidArgument);
}

// The result hash of each committed frame with the scalar kernels, checked
// equal on every other kernel variant this machine has.
static std::vector<uint64_t> hashes_on_every_variant(hbeo::Estimator& est, int steps, uint64_t seed) {
  const k::Isa original = k::isa_active();
  std::vector<uint64_t> ref;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    REQUIRE(k::isa_force(k::Isa::kScalar));
    ref.push_back(run_hash(est, f.view(), steps, seed));
    for (k::Isa isa : {k::Isa::kSse2, k::Isa::kAvx2, k::Isa::kAvx512, k::Isa::kNeon}) {
      if (!k::isa_available(isa)) continue;
      REQUIRE(k::isa_force(isa));
      INFO("frame " << name << ", variant " << k::isa_name(isa));
      CHECK(run_hash(est, f.view(), steps, seed) == ref.back());
    }
  }
  k::isa_force(original);
  return ref;
}

TEST_CASE("same inputs, seed and budget give the same bits, on every kernel variant") {
  Rig rig;
  const std::vector<uint64_t> ref = hashes_on_every_variant(rig.est, 30, 7);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    Frame f;
    REQUIRE(load_frame(kFrameNames[i], &f));
    CHECK(run_hash(rig.est, f.view(), 30, 7) == ref[i]);
    CHECK(run_hash(rig.est, f.view(), 30, 8) != ref[i]);
  }
}

TEST_CASE("anytime: the best so far never gets worse and is a prefix of a longer run") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[2], &f));
  Rig rig, shorter;
  hbeo::Estimator& est = rig.est;
  const int N = 60;
  REQUIRE(est.begin(f.view(), 11, N) == Status::kOk);
  CHECK(est.result().steps_done == 0);
  float prev = -std::numeric_limits<float>::infinity();
  float prev_lik = prev;
  for (int i = 0; i < N; ++i) {
    REQUIRE(est.step() == Status::kOk);
    const hbeo::Result& r = est.result();
    REQUIRE(r.steps_done == i + 1);
    REQUIRE(r.n_top == std::min(i + 1, est.options().top_k));
    CHECK(r.top[0].log_post >= prev);
    CHECK(r.mle_candidate.log_lik >= prev_lik);
    for (int j = 1; j < r.n_top; ++j) CHECK(r.top[j - 1].log_post >= r.top[j].log_post);
    prev = r.top[0].log_post;
    prev_lik = r.mle_candidate.log_lik;
    if (i % 13 == 4) {
      // A run with budget i + 1 is exactly this run's first i + 1 steps.
      hbeo::Result s;
      hbeo::Budget b;
      b.steps = i + 1;
      REQUIRE(shorter.est.estimate(f.view(), b, 11, &s) == Status::kOk);
      REQUIRE(s.n_top == r.n_top);
      CHECK(std::memcmp(s.top, r.top, sizeof(hbeo::Candidate) * std::size_t(r.n_top)) == 0);
      CHECK(std::memcmp(s.map.R, r.map.R, sizeof s.map.R) == 0);
    }
  }
  CHECK(est.step() == Status::kBudgetExhausted);
  const hbeo::Result& r = est.result();
  // MAP is eq. 10's argmax among the samples; MLE eq. 9's.
  CHECK(r.top[0].log_post >= r.mle_candidate.log_post);
  CHECK(r.mle_candidate.log_lik >= r.top[0].log_lik);
  // Poses are reported in the real camera: ray_R * R_crop.
  float Rc[9], R[9];
  k::so3_exp(r.top[0].r_crop, Rc);
  k::so3_mul(r.ray_R, Rc, R);
  CHECK(k::so3_geodesic_deg(R, r.map.R) < 0.05f);
  float sum = 0;
  for (int c = 0; c < r.n_classes; ++c) sum += r.class_prob[c];
  CHECK(sum == Approx(1.0f).epsilon(1e-5));
  CHECK(r.shape_dim == model::kModel.shape_dim);
  REQUIRE(r.shape != nullptr);
}

TEST_CASE("posterior candidates: e_R and ln posterior follow eqs. 7, 8, 10") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[0], &f));
  hbeo::Options o = hbeo::Options::paper();
  o.top_k = hbeo::kMaxTopK;
  Rig rig(o);
  REQUIRE(rig.est.begin(f.view(), 3, 16) == Status::kOk);
  REQUIRE(rig.est.run() == Status::kOk);
  const hbeo::Result& r = rig.est.result();
  REQUIRE(r.n_top == 16);
  for (int i = 0; i < r.n_top; ++i) {
    const hbeo::Candidate& c = r.top[i];
    CHECK(c.e_r > 0.0f);
    double e4 = std::pow(double(c.e_r), 4.0);
    CHECK(double(c.log_post) == Approx(double(c.log_lik) - std::log(e4 + 1.0)).margin(1e-3));
    CHECK(c.log_lik == Approx(k::gmm3_log_density(rig.est.frame().density.pass[0], c.r_crop)));
  }
}

TEST_CASE("top-k separation: the kept poses are distinct modes, the MAP the same sample") {
  const float seps[] = {10.0f, 40.0f, 120.0f};
  int differs = 0;  // runs whose separated top k is not the plain one
  for (int fi = 0; fi < 4; ++fi) {
    Frame f;
    REQUIRE(load_frame(kFrameNames[fi], &f));
    for (float sep : seps) {
      CAPTURE(fi, sep);
      // Every candidate of a 16-step run (top 16, nothing pruned), in step order.
      hbeo::Options all = hbeo::Options::paper();
      all.top_k = hbeo::kMaxTopK;
      all.prune = false;
      Rig ra(all);
      hbeo::Result r_all;
      REQUIRE(ra.est.estimate(f.view(), hbeo::Budget{16}, 7 + fi, &r_all) == Status::kOk);
      std::vector<hbeo::Candidate> stream(r_all.top, r_all.top + r_all.n_top);
      std::sort(stream.begin(), stream.end(),
                [](const hbeo::Candidate& a, const hbeo::Candidate& b) { return a.step < b.step; });
      // The rule, by brute force: a candidate within sep of a kept one that
      // scores at least as well is dropped; otherwise it drops the kept ones
      // within sep and joins in score order (after equal scores); k at most.
      const int k = 4;
      auto angle = [](const hbeo::Candidate& a, const hbeo::Candidate& b) {
        float Ra[9], Rb[9];
        k::so3_exp(a.r_crop, Ra);
        k::so3_exp(b.r_crop, Rb);
        return k::so3_geodesic_deg(Ra, Rb);
      };
      std::vector<hbeo::Candidate> kept;
      for (const hbeo::Candidate& c : stream) {
        bool drop = false;
        for (const hbeo::Candidate& e : kept) drop |= angle(c, e) < sep && e.log_post >= c.log_post;
        if (drop) continue;
        kept.erase(std::remove_if(kept.begin(), kept.end(), [&](const hbeo::Candidate& e) { return angle(c, e) < sep; }),
                   kept.end());
        auto at = std::upper_bound(kept.begin(), kept.end(), c, [](const hbeo::Candidate& a, const hbeo::Candidate& b) {
          return a.log_post > b.log_post;
        });
        kept.insert(at, c);
        if (int(kept.size()) > k) kept.resize(std::size_t(k));
      }
      hbeo::Options o = hbeo::Options::paper();
      o.top_k = k;
      o.top_k_separation_deg = sep;
      Rig rs(o);
      hbeo::Result r;
      REQUIRE(rs.est.estimate(f.view(), hbeo::Budget{16}, 7 + fi, &r) == Status::kOk);
      REQUIRE(r.n_top == int(kept.size()));
      for (int i = 0; i < r.n_top; ++i) CHECK(r.top[i].step == kept[std::size_t(i)].step);
      for (int i = 0; i < r.n_top; ++i) differs += r.top[i].step != r_all.top[i].step ? 1 : 0;
      CHECK(std::memcmp(&r.top[0], &r_all.top[0], sizeof r.top[0]) == 0);

      // A long run: the top k pairwise apart, best first, the MAP the same
      // sample and the MLE the same as without the separation.
      o.top_k = 8;
      Rig rl(o);
      hbeo::Options plain = o;
      plain.top_k_separation_deg = 0.0f;
      Rig rp(plain);
      hbeo::Result a, b;
      REQUIRE(rl.est.estimate(f.view(), hbeo::Budget{100}, 3 + fi, &a) == Status::kOk);
      REQUIRE(rp.est.estimate(f.view(), hbeo::Budget{100}, 3 + fi, &b) == Status::kOk);
      CHECK(std::memcmp(&a.top[0], &b.top[0], sizeof a.top[0]) == 0);
      CHECK(std::memcmp(a.map.R, b.map.R, sizeof a.map.R) == 0);
      CHECK(std::memcmp(&a.mle_candidate, &b.mle_candidate, sizeof a.mle_candidate) == 0);
      CHECK(a.n_top >= 1);
      for (int i = 0; i < a.n_top; ++i)
        for (int j = i + 1; j < a.n_top; ++j) {
          CHECK(a.top[i].log_post >= a.top[j].log_post);
          CHECK(angle(a.top[i], a.top[j]) >= sep - 0.01f);
        }
    }
  }
  CHECK(differs > 0);
  // Out of range: refused at init.
  for (float bad : {-1.0f, 181.0f, std::numeric_limits<float>::quiet_NaN()}) {
    hbeo::Options o;
    o.top_k_separation_deg = bad;
    Arena arena{model::kArenaBytes};
    hbeo::Estimator est;
    CHECK(est.init(arena.base, arena.size, &model::kModel, o) == Status::kInvalidArgument);
  }
}

TEST_CASE("modes") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[3], &f));
  SECTION("likelihood: no raycast, MAP = MLE") {
    hbeo::Options o = hbeo::Options::paper();
    o.mode = hbeo::Mode::kLikelihood;
    Rig rig(o);
    hbeo::Result r;
    REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{40}, 5, &r) == Status::kOk);
    CHECK(r.top[0].e_r == -1.0f);
    CHECK(r.top[0].step == r.mle_candidate.step);
    CHECK(std::memcmp(r.map.R, r.mle.R, sizeof r.map.R) == 0);
  }
  SECTION("point estimate: one step, the heaviest component's mean") {
    hbeo::Options o = hbeo::Options::paper();
    o.mode = hbeo::Mode::kPointEstimate;
    Rig rig(o);
    hbeo::Result r;
    REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{40}, 5, &r) == Status::kOk);
    CHECK(r.steps_done == 1);
    const k::Gmm3& g = rig.est.frame().density.pass[0];
    int best = 0;
    for (int i = 1; i < g.k; ++i)
      if (g.weight[i] > g.weight[best]) best = i;
    CHECK(std::memcmp(r.top[0].r_crop, g.mean[best], 12) == 0);
  }
  SECTION("means first: the first K steps are the means by weight") {
    hbeo::Options o = hbeo::Options::paper();
    o.means_first = true;
    o.top_k = hbeo::kMaxTopK;
    Rig rig(o);
    REQUIRE(rig.est.begin(f.view(), 5, 12) == Status::kOk);
    const k::Gmm3& g = rig.est.frame().density.pass[0];
    float last_w = 2.0f;
    for (int i = 0; i < g.k; ++i) {
      REQUIRE(rig.est.step() == Status::kOk);
      const hbeo::Result& r = rig.est.result();
      const hbeo::Candidate* c = nullptr;
      for (int j = 0; j < r.n_top; ++j)
        if (r.top[j].step == i) c = &r.top[j];
      REQUIRE(c != nullptr);
      int which = -1;
      for (int m = 0; m < g.k; ++m)
        if (std::memcmp(c->r_crop, g.mean[m], 12) == 0) which = m;
      REQUIRE(which >= 0);
      CHECK(g.weight[which] <= last_w);
      last_w = g.weight[which];
    }
  }
  SECTION("uniform SO(3) scored by e_R only") {
    hbeo::Options o = hbeo::Options::paper();
    o.mode = hbeo::Mode::kUniformSdf;
    Rig rig(o);
    hbeo::Result r;
    REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{30}, 5, &r) == Status::kOk);
    for (int i = 0; i < r.n_top; ++i) {
      const float e = r.top[i].e_r;
      CHECK(r.top[i].log_post == Approx(-std::log(double(e) * e * e * e + 1.0)).margin(1e-3));
    }
  }
  SECTION("depth residual: switchable, changes only the score") {
    hbeo::Options o = hbeo::Options::paper();
    o.depth_residual = true;
    Rig with(o), without;
    hbeo::Result a, b;
    REQUIRE(with.est.estimate(f.view(), hbeo::Budget{20}, 5, &a) == Status::kOk);
    REQUIRE(without.est.estimate(f.view(), hbeo::Budget{20}, 5, &b) == Status::kOk);
    // The penalty is w times a mean of values clipped to [0, clip].
    for (int i = 0; i < a.n_top; ++i) {
      const float paper = a.top[i].log_lik - std::log(std::pow(a.top[i].e_r, 4.0f) + 1.0f);
      CHECK(a.top[i].log_post <= paper + 1e-3f);
      CHECK(a.top[i].log_post >= paper - o.depth_residual_weight * o.depth_residual_clip - 1e-3f);
    }
    CHECK(hbeo::result_hash(a) != hbeo::result_hash(b));
    for (float bad : {0.0f, -1.0f, std::nanf("")}) {
      hbeo::Options q = o;
      q.depth_residual_clip = bad;
      Arena arena(model::kArenaBytes);
      hbeo::Estimator est;
      CHECK(est.init(arena.base, model::kArenaBytes, &model::kModel, q) == Status::kInvalidArgument);
      q = o;
      q.depth_residual_weight = bad == 0.0f ? -2.0f : bad;
      CHECK(est.init(arena.base, model::kArenaBytes, &model::kModel, q) == Status::kInvalidArgument);
    }
  }
  SECTION("sdf weight: w scales the silhouette term, 0 leaves the mixture alone") {
    Rig paper;  // default weight 1: the paper's eq. 10 (golden runs hold its bits)
    hbeo::Result p;
    REQUIRE(paper.est.estimate(f.view(), hbeo::Budget{20}, 5, &p) == Status::kOk);
    for (float w : {0.0f, 0.5f, 1.0f, 3.0f}) {
      hbeo::Options o = hbeo::Options::paper();
      o.sdf_weight = w;
      Rig rig(o);
      hbeo::Result r;
      REQUIRE(rig.est.estimate(f.view(), hbeo::Budget{20}, 5, &r) == Status::kOk);
      for (int i = 0; i < r.n_top; ++i) {
        const double e = r.top[i].e_r;
        CHECK(r.top[i].e_r >= 0.0f);
        CHECK(r.top[i].log_post ==
              Approx(r.top[i].log_lik - w * std::log(e * e * e * e + 1.0)).margin(2e-3));
      }
      // Weight 0: the MAP is the most likely sample, as in likelihood mode.
      if (w == 0.0f) {
        hbeo::Options ol = hbeo::Options::paper();
        ol.mode = hbeo::Mode::kLikelihood;
        Rig lik(ol);
        hbeo::Result l;
        REQUIRE(lik.est.estimate(f.view(), hbeo::Budget{20}, 5, &l) == Status::kOk);
        CHECK(std::memcmp(r.map.r, l.map.r, sizeof r.map.r) == 0);
      } else if (w != 1.0f) {
        CHECK(hbeo::result_hash(r) != hbeo::result_hash(p));
      }
    }
    for (float bad : {-0.5f, std::nanf(""), INFINITY}) {
      hbeo::Options q2 = hbeo::Options::paper();
      q2.sdf_weight = bad;
      Arena arena(model::kArenaBytes);
      hbeo::Estimator est;
      CHECK(est.init(arena.base, model::kArenaBytes, &model::kModel, q2) == Status::kInvalidArgument);
    }
  }
}

TEST_CASE("deadline from the caller's clock") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  Rig rig;
  uint64_t ticks = 0;
  hbeo::Budget b;
  b.steps = 50;
  b.clock = fake_clock;
  b.clock_ctx = &ticks;
  b.deadline_ns = 10;
  hbeo::Result r;
  CHECK(rig.est.estimate(f.view(), b, 1, &r) == Status::kDeadline);
  CHECK(r.status == Status::kDeadline);
  // The clock is read before every step, the first included: 1..9 before
  // steps 0..8, then 10 stops.
  CHECK(r.steps_done == 9);
  CHECK(ticks == 10);
  b.deadline_ns = 1000000;
  ticks = 0;
  CHECK(rig.est.estimate(f.view(), b, 1, &r) == Status::kOk);
  CHECK(r.steps_done == 50);
  SECTION("a deadline already past: no step, and no pose") {
    ticks = 100;
    b.deadline_ns = 10;
    CHECK(rig.est.estimate(f.view(), b, 1, &r) == Status::kDeadline);
    CHECK(r.steps_done == 0);
    CHECK(r.status == Status::kNoCandidate);
    CHECK(r.n_top == 0);
  }
}

TEST_CASE("bad inputs give a clear status, never a crash") {
  Rig rig;
  hbeo::Estimator& est = rig.est;
  hbeo::Result r;
  auto expect = [&](const hbeo::View& v, int budget, Status want) {
    Status s = est.estimate(v, hbeo::Budget{budget}, 1, &r);
    CHECK(s == want);
    CHECK(r.status == want);
    if (want != Status::kOk) CHECK(std::strlen(est.message()) > 5);
  };
  Synthetic good(80, 60, 20, 15, 50, 40);
  expect(good.view(), 3, Status::kOk);
  {
    Synthetic s = good;
    s.depth[std::size_t(20) * 80 + 30] = std::numeric_limits<float>::quiet_NaN();
    expect(s.view(), 3, Status::kBadDepth);
    s.depth[std::size_t(20) * 80 + 30] = -1.0f;
    expect(s.view(), 3, Status::kBadDepth);
    s.depth[std::size_t(20) * 80 + 30] = std::numeric_limits<float>::infinity();
    expect(s.view(), 3, Status::kBadDepth);
  }
  {
    Synthetic s(80, 60, 0, 0, -1, -1);  // empty mask
    expect(s.view(), 3, Status::kEmptyMask);
    Synthetic one(80, 60, 10, 10, 10, 10);
    expect(one.view(), 3, Status::kMaskTooSmall);
    Synthetic line(80, 60, 10, 10, 40, 10);
    expect(line.view(), 3, Status::kMaskTooSmall);
  }
  {
    Synthetic big(2000, 8, 10, 2, 40, 6);
    expect(big.view(), 3, Status::kSizeTooLarge);
  }
  expect(good.view(), 0, Status::kInvalidArgument);
  expect(good.view(), -5, Status::kInvalidArgument);
  {
    hbeo::View v = good.view();
    v.image.mask = nullptr;
    expect(v, 3, Status::kInvalidArgument);
    v = good.view();
    v.image.depth_m = nullptr;
    expect(v, 3, Status::kInvalidArgument);
    v = good.view();
    v.camera.fx = 0.0f;
    expect(v, 3, Status::kInvalidArgument);
    v = good.view();
    v.image.width = -3;
    expect(v, 3, Status::kInvalidArgument);
  }
  {
    // Depth in mm with a zero inside the mask.
    std::vector<uint16_t> mm(80 * 60, 1500);
    hbeo::View v = good.view();
    v.image.depth_m = nullptr;
    v.image.depth_mm = mm.data();
    expect(v, 3, Status::kOk);
    mm[std::size_t(30) * 80 + 30] = 0;
    expect(v, 3, Status::kBadDepth);
  }
  CHECK(est.estimate(good.view(), hbeo::Budget{3}, 1, nullptr) == Status::kInvalidArgument);

  hbeo::Estimator fresh;
  CHECK(fresh.step() == Status::kNotReady);
  CHECK(fresh.begin(good.view(), 1, 3) == Status::kNotReady);
  CHECK(fresh.run() == Status::kNotReady);
  CHECK(fresh.estimate(good.view(), hbeo::Budget{3}, 1, &r) == Status::kNotReady);
  Arena a(model::kArenaBytes);
  CHECK(fresh.init(nullptr, model::kArenaBytes, &model::kModel) == Status::kInvalidArgument);
  CHECK(fresh.init(a.base, a.size, nullptr) == Status::kInvalidArgument);
  hbeo::Options o = hbeo::Options::paper();
  o.top_k = 0;
  CHECK(fresh.init(a.base, a.size, &model::kModel, o) == Status::kInvalidArgument);
  o.top_k = hbeo::kMaxTopK + 1;
  CHECK(fresh.init(a.base, a.size, &model::kModel, o) == Status::kInvalidArgument);
  o = hbeo::Options::paper();
  o.prior_eps = 0.0f;
  CHECK(fresh.init(a.base, a.size, &model::kModel, o) == Status::kInvalidArgument);
  o = hbeo::Options::paper();
  o.mode = static_cast<hbeo::Mode>(9);
  CHECK(fresh.init(a.base, a.size, &model::kModel, o) == Status::kInvalidArgument);
  // A failed init leaves the estimator unusable, not half-usable.
  CHECK(fresh.begin(good.view(), 1, 3) == Status::kNotReady);
}

TEST_CASE("corrupt model descriptors are refused at init") {
  Arena a(model::kArenaBytes * 2);
  hbeo::Estimator est;
  auto refuse = [&](const hbeo::ModelDesc& m) {
    CHECK(est.init(a.base, a.size, &m) == Status::kBadModel);
    CHECK(std::strlen(est.message()) > 5);
  };
  hbeo::ModelDesc m = model::kModel;
  m.magic ^= 1;
  refuse(m);
  m = model::kModel;
  m.n_layers = 0;
  refuse(m);
  m.n_layers = hbeo::kMaxLayers + 1;
  refuse(m);
  m = model::kModel;
  m.n_classes = 3;  // head size no longer matches
  refuse(m);
  m = model::kModel;
  m.grid = 30;
  refuse(m);
  m = model::kModel;
  m.mdn_k = 9;
  refuse(m);
  m = model::kModel;
  m.basis = nullptr;
  refuse(m);
  m = model::kModel;
  m.input = 1000;
  refuse(m);
  m = model::kModel;
  m.adapter_margin = std::numeric_limits<float>::quiet_NaN();
  refuse(m);
  m = model::kModel;
  m.head = static_cast<hbeo::HeadType>(7);
  refuse(m);
  std::vector<hbeo::LayerDesc> layers(model::kLayers, model::kLayers + model::kModel.n_layers);
  m = model::kModel;
  m.layers = layers.data();
  layers[2].in_c = 31;
  refuse(m);
  std::copy(model::kLayers, model::kLayers + model::kModel.n_layers, layers.begin());  // in place: m.layers stays valid
  layers[0].weight = nullptr;
  refuse(m);
  std::copy(model::kLayers, model::kLayers + model::kModel.n_layers, layers.begin());  // in place: m.layers stays valid
  layers[1].stride = 0;
  refuse(m);
  std::copy(model::kLayers, model::kLayers + model::kModel.n_layers, layers.begin());  // in place: m.layers stays valid
  layers[6].act = hbeo::kernels::Act::kRelu;
  refuse(m);
  CHECK(hbeo::arena_bytes(m) == 0);

  // Weights that overflow to Inf: init accepts the shape, begin refuses.
  hbeo::codegen::WeightsFile wf = hbeo::codegen::make_random_model({});
  for (auto& t : wf.tensors) {
    if (t.name == "layer.5.weight") {
      float* w = reinterpret_cast<float*>(t.data.data());
      for (std::size_t i = 0; i < t.numel(); ++i) w[i] = 3e38f;
    }
  }
  hbeo::codegen::LoadedModel lm;
  std::string err;
  REQUIRE(hbeo::codegen::load_model(wf, "inf", &lm, &err));
  REQUIRE(est.init(a.base, a.size, &lm.desc) == Status::kOk);
  Frame f;
  REQUIRE(load_frame(kFrameNames[0], &f));
  hbeo::Result r;
  CHECK(est.estimate(f.view(), hbeo::Budget{3}, 1, &r) == Status::kBadModel);
}

TEST_CASE("regression-head model: point estimate only") {
  hbeo::codegen::RandomModelOptions ro;
  ro.mdn = false;
  ro.shape_dim = 16;
  hbeo::codegen::LoadedModel lm;
  std::string err;
  REQUIRE(hbeo::codegen::load_model(hbeo::codegen::make_random_model(ro), "reg", &lm, &err));
  Arena a(hbeo::arena_bytes(lm.desc));
  hbeo::Estimator est;
  CHECK(est.init(a.base, a.size, &lm.desc) == Status::kInvalidArgument);  // posterior needs mdn
  hbeo::Options o = hbeo::Options::paper();
  o.mode = hbeo::Mode::kPointEstimate;
  REQUIRE(est.init(a.base, a.size, &lm.desc, o) == Status::kOk);
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  hbeo::Result r;
  REQUIRE(est.estimate(f.view(), hbeo::Budget{100}, 1, &r) == Status::kOk);
  CHECK(r.steps_done == 1);
  const float* pose = est.frame().head + lm.desc.shape_dim + lm.desc.n_classes;
  CHECK(std::memcmp(r.top[0].r_crop, pose, 12) == 0);
  hbeo::Options om = o;
  om.mirror_tta = true;  // the mirror needs a mixture: dropped, the same answer
  om.completion = true;  // not rendered: dropped
  REQUIRE(est.init(a.base, a.size, &lm.desc, om) == Status::kOk);
  CHECK(!est.options().mirror_tta);
  CHECK(!est.options().completion);
  hbeo::Result rm;
  REQUIRE(est.estimate(f.view(), hbeo::Budget{100}, 1, &rm) == Status::kOk);
  CHECK(std::memcmp(rm.top[0].r_crop, r.top[0].r_crop, 12) == 0);
  o.mode = hbeo::Mode::kUniformSdf;
  REQUIRE(est.init(a.base, a.size, &lm.desc, o) == Status::kOk);
  REQUIRE(est.estimate(f.view(), hbeo::Budget{10}, 1, &r) == Status::kOk);
  CHECK(r.steps_done == 10);
}

TEST_CASE("random views: every status is a documented one, results are finite") {
  Rig rig;
  std::mt19937 rng(1234);
  int ok_count = 0;
  for (int it = 0; it < 60; ++it) {
    int w = 8 + int(rng() % 200), h = 8 + int(rng() % 150);
    int x0 = int(rng() % w), y0 = int(rng() % h);
    int x1 = std::min(w - 1, x0 + int(rng() % 60)), y1 = std::min(h - 1, y0 + int(rng() % 60));
    Synthetic s(w, h, x0, y0, x1, y1);
    // Random holes and speckle in the mask.
    for (int i = 0; i < 20; ++i) s.mask[rng() % s.mask.size()] ^= 1;
    for (std::size_t i = 0; i < s.depth.size(); ++i)
      if (s.mask[i] && s.depth[i] == 0.0f) s.depth[i] = 1.0f;
    hbeo::Result r;
    Status st = rig.est.estimate(s.view(), hbeo::Budget{2}, it, &r);
    CHECK((st == Status::kOk || st == Status::kMaskTooSmall || st == Status::kEmptyMask ||
           st == Status::kPoseUnsupported));
    if (st == Status::kPoseUnsupported) {  // the class, never a pose
      CHECK(((model::kModel.no_pose_classes >> r.class_id) & 1u));
      CHECK(r.n_top == 0);
    }
    if (st == Status::kOk) {
      ++ok_count;
      for (int i = 0; i < 9; ++i) CHECK(std::isfinite(r.map.R[i]));
    }
  }
  CHECK(ok_count > 20);
}

TEST_CASE("XNNPACK backend: same interface, network within tolerance of the reference") {
  Arena a(hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) + 64);
  hbeo::Options o = hbeo::Options::paper();
  o.backend = hbeo::Backend::kXnnpack;
  hbeo::Estimator x;
  Status s = x.init(a.base, a.size, &model::kModel, o);
#if defined(HBEO_TEST_HAVE_XNNPACK)
  // The build has XNNPACK: the backend must be there, not skipped.
  REQUIRE(hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) != 0);
#endif
  if (hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) == 0) {
    CHECK(s == Status::kBackendError);  // built without XNNPACK
    WARN("built without XNNPACK: backend not tested");
    return;
  }
  REQUIRE(s == Status::kOk);
  CHECK(x.backend_bytes_used() > 0);
  CHECK(x.backend_bytes_used() <= hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack));
  WARN("XNNPACK arena: bound " << hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack)
                               << " bytes, network used " << x.backend_bytes_used()
                               << " of its region");
  Rig ref;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    REQUIRE(x.begin(f.view(), 1, 5) == Status::kOk);
    REQUIRE(ref.est.begin(f.view(), 1, 5) == Status::kOk);
    const int n = hbeo::model_head_outputs(model::kModel);
    for (int i = 0; i < n; ++i)
      CHECK(x.frame().head[i] == Approx(ref.est.frame().head[i]).margin(1e-4).epsilon(1e-4));
    REQUIRE(x.run() == Status::kOk);
    CHECK(x.result().steps_done == 5);
  }
  // The test-time mirror mirrors the network input in place and back: both
  // passes stay within tolerance of the reference's, and the input crop is
  // restored.
  hbeo::Options om = o;
  om.mirror_tta = true;
  hbeo::Options rm = hbeo::Options::paper();
  rm.mirror_tta = true;
  Arena a2(hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) + 64);
  hbeo::Estimator xm;
  REQUIRE(xm.init(a2.base, a2.size, &model::kModel, om) == Status::kOk);
  Rig refm(rm);
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    REQUIRE(xm.begin(f.view(), 1, 5) == Status::kOk);
    REQUIRE(refm.est.begin(f.view(), 1, 5) == Status::kOk);
    REQUIRE(ref.est.begin(f.view(), 1, 5) == Status::kOk);
    const int C = model::kModel.input;
    CHECK(std::memcmp(xm.frame().crop_depth, ref.est.frame().crop_depth, sizeof(float) * std::size_t(C) * C) == 0);
    const k::Gmm3 &gx = xm.frame().density.pass[1], &gr = refm.est.frame().density.pass[1];
    REQUIRE(gx.k == gr.k);
    for (int c = 0; c < gx.k; ++c) {
      CHECK(gx.weight[c] == Approx(gr.weight[c]).margin(1e-3));
      for (int d = 0; d < 3; ++d) CHECK(gx.mean[c][d] == Approx(gr.mean[c][d]).margin(1e-3));
    }
    REQUIRE(xm.run() == Status::kOk);
  }
}

TEST_CASE("known shape: the verifier raycasts the caller's grid, checked at begin") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  const hbeo::ModelDesc& m = model::kModel;
  const int g = m.grid, c = m.input, px = c * c;
  // A box of half extents (0.45, 0.2, 0.25): a car-like block, not the decoded shape.
  std::vector<uint8_t> occ(std::size_t(g) * g * g, 0);
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const float p[3] = {(x + 0.5f) / g - 0.5f, (y + 0.5f) / g - 0.5f, (z + 0.5f) / g - 0.5f};
        occ[std::size_t((z * g + y) * g + x)] =
            std::fabs(p[0]) < 0.45f && std::fabs(p[1]) < 0.2f && std::fabs(p[2]) < 0.25f;
      }
  auto known = std::make_unique<k::VoxelGrid>();
  REQUIRE(k::voxel_grid_build_u8(occ.data(), g, known.get()) == Status::kOk);

  hbeo::Options o = hbeo::Options::paper();
  o.top_k = hbeo::kMaxTopK;
  Rig with(o), without(o);
  REQUIRE(with.est.begin(f.view(), 9, 12, known.get()) == Status::kOk);
  REQUIRE(with.est.run() == Status::kOk);
  REQUIRE(without.est.begin(f.view(), 9, 12) == Status::kOk);
  REQUIRE(without.est.run() == Status::kOk);
  const hbeo::Result& a = with.est.result();
  const hbeo::Result& b = without.est.result();
  // Same network: same class, shape coefficients and mixture samples; other scores.
  CHECK(a.class_id == b.class_id);
  CHECK(std::memcmp(a.shape, b.shape, sizeof(float) * std::size_t(a.shape_dim)) == 0);
  CHECK(hbeo::result_hash(a) != hbeo::result_hash(b));

  // Every candidate's e_R is the SDF error of the known box at its pose.
  std::vector<uint8_t> in_mask(px), sil(px), scratch(k::sdf_scratch_bytes(c, c));
  std::vector<float> in_sdf(px), cand_sdf(px);
  for (int p = 0; p < px; ++p) in_mask[p] = with.est.frame().crop_depth[p] != m.adapter_background;
  REQUIRE(k::sdf_f32_u8(in_mask.data(), c, c, in_sdf.data(), scratch.data(), scratch.size()) == Status::kOk);
  for (int i = 0; i < a.n_top; ++i) {
    float R[9];
    k::so3_exp(a.top[i].r_crop, R);
    REQUIRE(k::raycast_ortho_fitted(*known, R, c, m.adapter_margin, nullptr, sil.data(), nullptr) == Status::kOk);
    REQUIRE(k::sdf_f32_u8(sil.data(), c, c, cand_sdf.data(), scratch.data(), scratch.size()) == Status::kOk);
    CHECK(a.top[i].e_r == k::sdf_error_frobenius(in_sdf.data(), cand_sdf.data(), px));
  }

  // Refused: another grid size, an empty grid, stray bits beyond the grid.
  auto other = std::make_unique<k::VoxelGrid>();
  std::vector<uint8_t> occ16(16 * 16 * 16, 1);
  REQUIRE(k::voxel_grid_build_u8(occ16.data(), 16, other.get()) == Status::kOk);
  CHECK(with.est.begin(f.view(), 9, 12, other.get()) == Status::kInvalidArgument);
  CHECK(std::strlen(with.est.message()) > 10);
  CHECK(with.est.step() == Status::kNotReady);
  std::vector<uint8_t> none(std::size_t(g) * g * g, 0);
  REQUIRE(k::voxel_grid_build_u8(none.data(), g, other.get()) == Status::kOk);
  CHECK(with.est.begin(f.view(), 9, 12, other.get()) == Status::kInvalidArgument);
  *other = *known;
  other->rows[5] |= uint64_t(1) << 40;
  CHECK(with.est.begin(f.view(), 9, 12, other.get()) == Status::kInvalidArgument);
  // And the estimator still works afterwards.
  CHECK(with.est.begin(f.view(), 9, 12, known.get()) == Status::kOk);

  // With the defaults' completion on, a known shape runs no completion
  // phase: the same bits as with it off, and every residual unset; the next
  // frame without a known shape completes again.
  hbeo::Options d = hbeo::Options();
  d.retrieval_candidates = 0;  // the completion, not the model's shape library
  hbeo::Options d_off = d;
  d_off.completion = false;
  Rig dc(d), dn(d_off);
  REQUIRE(dc.est.options().completion);
  REQUIRE(dc.est.begin(f.view(), 9, 20, known.get()) == Status::kOk);
  REQUIRE(dc.est.run() == Status::kOk);
  REQUIRE(dn.est.begin(f.view(), 9, 20, known.get()) == Status::kOk);
  REQUIRE(dn.est.run() == Status::kOk);
  CHECK(dc.est.result().completion_steps == 0);
  CHECK(hbeo::result_hash(dc.est.result()) == hbeo::result_hash(dn.est.result()));
  for (int i = 0; i < dc.est.result().n_top; ++i) CHECK(dc.est.result().top[i].completion == -1.0f);
  REQUIRE(dc.est.begin(f.view(), 9, 20) == Status::kOk);
  REQUIRE(dc.est.run() == Status::kOk);
  CHECK(dc.est.result().completion_steps == dc.est.result().n_top);
  CHECK(dc.est.step() == Status::kBudgetExhausted);
}

namespace {

// An orthographic view of a slanted box in a crop-sized image: what an
// option for pinhole views only must leave alone, bit for bit.
struct OrthoBox {
  static constexpr int C = model::kModel.input;
  std::vector<float> depth = std::vector<float>(std::size_t(C) * C, 0.0f);
  std::vector<uint8_t> mask = std::vector<uint8_t>(std::size_t(C) * C, 0);
  OrthoBox() {
    for (int y = 10; y < 50; ++y)
      for (int x = 14; x < 44; ++x) {
        mask[std::size_t(y) * C + x] = 1;
        depth[std::size_t(y) * C + x] = 2.0f + 0.01f * float(x);
      }
  }
  hbeo::View view() const {
    hbeo::View v;
    v.image.width = v.image.height = C;
    v.image.depth_m = depth.data();
    v.image.mask = mask.data();
    v.camera = k::Camera{float(C), float(C), 0.0f, 0.0f, 1};
    return v;
  }
};

}  // namespace

TEST_CASE("perspective verifier: pinhole views only, changes only the score") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[2], &f));
  hbeo::Options o = hbeo::Options::paper();
  o.perspective = true;
  o.top_k = hbeo::kMaxTopK;
  hbeo::Options plain = o;
  plain.perspective = false;
  Rig with(o), without(plain);
  hbeo::Result a, b;
  REQUIRE(with.est.estimate(f.view(), hbeo::Budget{20}, 5, &a) == Status::kOk);
  REQUIRE(without.est.estimate(f.view(), hbeo::Budget{20}, 5, &b) == Status::kOk);
  CHECK(hbeo::result_hash(a) != hbeo::result_hash(b));
  CHECK(a.class_id == b.class_id);
  CHECK(std::memcmp(&a.mle, &b.mle, sizeof a.mle) == 0);  // same draws, same densities
  for (int i = 0; i < a.n_top; ++i) {
    CHECK(std::isfinite(a.top[i].e_r));
    CHECK(a.top[i].e_r > 0.0f);
  }
  // An orthographic view ignores the switch: the same bits.
  const OrthoBox box;
  REQUIRE(with.est.estimate(box.view(), hbeo::Budget{10}, 5, &a) == Status::kOk);
  REQUIRE(without.est.estimate(box.view(), hbeo::Budget{10}, 5, &b) == Status::kOk);
  CHECK(hbeo::result_hash(a) == hbeo::result_hash(b));
}

TEST_CASE("rectify: pinhole views only; the network reads the rectified crop") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[1], &f));
  const int C = model::kModel.input;
  const std::size_t px = std::size_t(C) * C;
  hbeo::Options plain = hbeo::Options::paper();
  plain.top_k = 4;
  hbeo::Options rect = plain;
  rect.rectify = true;
  hbeo::Options rect_persp = rect;
  rect_persp.perspective = true;
  hbeo::Options persp = plain;
  persp.perspective = true;
  Rig r0(plain), r1(rect), r2(rect_persp), r3(persp);
  hbeo::Result a, b, c, d;
  REQUIRE(r0.est.estimate(f.view(), hbeo::Budget{12}, 3, &a) == Status::kOk);
  REQUIRE(r1.est.estimate(f.view(), hbeo::Budget{12}, 3, &b) == Status::kOk);
  REQUIRE(r2.est.estimate(f.view(), hbeo::Budget{12}, 3, &c) == Status::kOk);
  REQUIRE(r3.est.estimate(f.view(), hbeo::Budget{12}, 3, &d) == Status::kOk);
  CHECK(hbeo_test::check_result(b) == nullptr);
  CHECK(hbeo_test::check_result(c) == nullptr);
  // The rectified crop is the one kernels::rectify_view gives for the view,
  // and the network's input: its head outputs differ from the plain crop's.
  {
    k::AdapterParams ap;
    ap.crop = C;
    ap.margin = model::kModel.adapter_margin;
    ap.background = model::kModel.adapter_background;
    std::vector<float> cd(px), rd(px);
    std::vector<uint8_t> cm(px), rm(px);
    k::AdapterInfo info;
    k::RectifyInfo ri;
    REQUIRE(k::adapt_view(f.view().image, f.view().camera, ap, cd.data(), cm.data(), &info) ==
            Status::kOk);
    REQUIRE(k::rectify_view(f.view().image, f.view().camera, ap, info, rd.data(), rm.data(), &ri) ==
            Status::kOk);
    const hbeo::FrameState& s0 = r0.est.frame();
    const hbeo::FrameState& s1 = r1.est.frame();
    const hbeo::FrameState& s2 = r2.est.frame();
    CHECK(std::memcmp(s0.crop_depth, cd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s1.crop_depth, rd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s1.crop_mask, rm.data(), px) == 0);
    CHECK(std::memcmp(&s1.rectify, &ri, sizeof ri) == 0);
    CHECK(std::memcmp(s0.crop_depth, s1.crop_depth, px * sizeof(float)) != 0);
    // With the perspective verifier the verifier keeps the adapter's crop.
    CHECK(std::memcmp(s2.crop_depth, cd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s2.crop_mask, cm.data(), px) == 0);
    // The completion back-projects the network's crop in every case.
    CHECK(std::memcmp(s0.net_depth, cd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s1.net_depth, rd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s2.net_depth, rd.data(), px * sizeof(float)) == 0);
    CHECK(std::memcmp(s2.net_mask, rm.data(), px) == 0);
    CHECK(s0.rectify.crop_pixels == 0);
  }
  const int hn = hbeo::model_head_outputs(model::kModel);
  CHECK(std::memcmp(r0.est.frame().head, r1.est.frame().head, sizeof(float) * hn) != 0);
  // Both rectified runs feed the network the same crop.
  CHECK(std::memcmp(r1.est.frame().head, r2.est.frame().head, sizeof(float) * hn) == 0);
  CHECK(hbeo::result_hash(a) != hbeo::result_hash(b));
  CHECK(hbeo::result_hash(c) != hbeo::result_hash(d));
  // Same ray, same rotation from the crop to the camera.
  CHECK(std::memcmp(a.ray_R, b.ray_R, sizeof a.ray_R) == 0);
  // An orthographic view ignores the switch: the same bits.
  const OrthoBox box;
  REQUIRE(r0.est.estimate(box.view(), hbeo::Budget{10}, 5, &a) == Status::kOk);
  REQUIRE(r1.est.estimate(box.view(), hbeo::Budget{10}, 5, &b) == Status::kOk);
  CHECK(hbeo::result_hash(a) == hbeo::result_hash(b));
}

namespace {

// h(|v|), h(t) = (1 - cos t) / t^2: the Haar density of SO(3) in axis-angle
// coordinates, in double.
double haar_h(const float* v) {
  const double t = std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2]);
  return t < 1e-4 ? 0.5 : (1.0 - std::cos(t)) / (t * t);
}

}  // namespace

TEST_CASE("test-time mirror: the pose map is an involution whose Jacobian is h(|r|) / h(|r'|)") {
  // The map keeps the Haar measure, so its Jacobian determinant is the ratio
  // the estimator applies to the mirrored pass's density.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int checked = 0;
  while (checked < 200) {
    float r[3] = {2.6f * u(rng), 2.6f * u(rng), 2.6f * u(rng)};
    const float t = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    float m[3], back[3];
    k::so3_mirror_lateral(r, m);
    const float tm = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    // Keep away from 0 and pi, where axis-angle coordinates fold.
    if (t < 0.2f || t > 2.6f || tm < 0.2f || tm > 2.6f) continue;
    ++checked;
    k::so3_mirror_lateral(m, back);
    for (int a = 0; a < 3; ++a) CHECK(back[a] == Approx(r[a]).margin(2e-5));
    double J[3][3];
    const float d = 1e-2f;
    for (int a = 0; a < 3; ++a) {
      float rp[3] = {r[0], r[1], r[2]}, rn[3] = {r[0], r[1], r[2]}, mp[3], mn[3];
      rp[a] += d;
      rn[a] -= d;
      k::so3_mirror_lateral(rp, mp);
      k::so3_mirror_lateral(rn, mn);
      for (int b = 0; b < 3; ++b) J[b][a] = (double(mp[b]) - double(mn[b])) / (2.0 * d);
    }
    const double det = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                       J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                       J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
    INFO("r = (" << r[0] << ", " << r[1] << ", " << r[2] << ")");
    CHECK(std::fabs(det) == Approx(haar_h(r) / haar_h(m)).epsilon(0.02));
  }
}

TEST_CASE("test-time mirror: the second pass reads the column-mirrored crop") {
  hbeo::Options o = hbeo::Options::paper();
  o.mirror_tta = true;
  o.top_k = hbeo::kMaxTopK;
  SECTION("not with uniform samples: dropped, the plain uniform baseline's bits") {
    hbeo::Options uni = o;
    uni.mode = hbeo::Mode::kUniformSdf;
    hbeo::Options plain = uni;
    plain.mirror_tta = false;
    Frame f;
    REQUIRE(load_frame(kFrameNames[0], &f));
    uint64_t h[2];
    for (int i = 0; i < 2; ++i) {
      Arena a(model::kArenaBytes);
      hbeo::Estimator est;
      REQUIRE(est.init(a.base, a.size, &model::kModel, i == 0 ? uni : plain) == Status::kOk);
      CHECK(!est.options().mirror_tta);
      hbeo::Result r;
      REQUIRE(est.estimate(f.view(), hbeo::Budget{20}, 3, &r) == Status::kOk);
      h[i] = hbeo::result_hash(r);
    }
    CHECK(h[0] == h[1]);
  }
  SECTION("a view and its column mirror swap the two passes") {
    // Orthographic views and their exact column mirrors: random blobs with a
    // slanted surface and a notch, anywhere in the image.
    std::mt19937 rng(20261213);
    const int W = 96, H = 80;
    int point_decided = 0;  // trials whose best mean is clear of the second
    for (int trial = 0; trial < 12; ++trial) {
      INFO("trial " << trial);
      std::vector<float> depth[2];
      std::vector<uint8_t> mask[2];
      for (int m = 0; m < 2; ++m) {
        depth[m].assign(std::size_t(W) * H, 0.0f);
        mask[m].assign(depth[m].size(), 0);
      }
      std::uniform_int_distribution<int> ux(2, W - 3), uy(2, H - 3);
      std::uniform_real_distribution<float> ud(0.0f, 0.3f);
      int x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
      if (x0 > x1)
        std::swap(x0, x1);
      if (y0 > y1)
        std::swap(y0, y1);
      x1 = std::max(x1, x0 + 6);
      y1 = std::max(y1, y0 + 6);
      // A blob with a slanted surface and a notch, so nothing is symmetric.
      for (int y = y0; y <= y1 && y < H; ++y)
        for (int x = x0; x <= x1 && x < W; ++x) {
          if ((x - x0) * 3 < (y - y0) && y > (y0 + y1) / 2)
            continue;
          const std::size_t p = std::size_t(y) * W + x,
                            q = std::size_t(y) * W + (W - 1 - x);
          const float d = 2.0f + 0.004f * float(x - x0) + 0.002f * float(y) +
                          ud(rng) * 0.01f;
          depth[0][p] = d;
          mask[0][p] = 1;
          depth[1][q] = d;
          mask[1][q] = 1;
        }
      hbeo::View v[2];
      for (int m = 0; m < 2; ++m) {
        v[m].image.width = W;
        v[m].image.height = H;
        v[m].image.depth_m = depth[m].data();
        v[m].image.mask = mask[m].data();
        v[m].camera = k::Camera{float(W), float(W), 0.0f, 0.0f, 1};
      }
      Rig a(o), b(o);
      const uint64_t seed = 3 + trial;
      REQUIRE(a.est.begin(v[0], seed, 6) == Status::kOk);
      REQUIRE(b.est.begin(v[1], seed, 6) == Status::kOk);
      // The crop of the mirrored image is the mirrored crop.
      const int C = model::kModel.input;
      bool crop_mirrored = true;
      for (int y = 0; y < C; ++y)
        for (int x = 0; x < C; ++x)
          crop_mirrored =
              crop_mirrored && a.est.frame().crop_depth[y * C + x] ==
                                   b.est.frame().crop_depth[y * C + (C - 1 - x)];
      REQUIRE(crop_mirrored);
      // So each view's mirrored pass is the other's plain pass, bit for bit,
      // and the averaged class probabilities agree.
      CHECK(std::memcmp(&a.est.frame().density.pass[1], &b.est.frame().density.pass[0],
                        sizeof(k::Gmm3)) == 0);
      CHECK(std::memcmp(&b.est.frame().density.pass[1], &a.est.frame().density.pass[0],
                        sizeof(k::Gmm3)) == 0);
      CHECK(std::memcmp(a.est.result().class_prob, b.est.result().class_prob,
                        sizeof(float) * hbeo::kMaxClasses) == 0);
      // Even steps draw from the plain mixture, odd steps from the mirrored
      // one, mapped back; ln p(r) is the equal mix of the two densities.
      const k::Gmm3 &g = a.est.frame().density.pass[0];
      const k::Gmm3 &gm = a.est.frame().density.pass[1];
      REQUIRE(g.k == model::kModel.mdn_k);
      REQUIRE(gm.k == g.k);
      for (int i = 0; i < 6; ++i) {
        hbeo::Candidate c;
        REQUIRE(a.est.step(&c) == Status::kOk);
        float want[3];
        if (i % 2 == 0) {
          k::gmm3_sample(g, seed, 0, uint64_t(i), want);
        } else {
          float rm[3];
          k::gmm3_sample(gm, seed, 0, uint64_t(i), rm);
          k::so3_mirror_lateral(rm, want);
        }
        CHECK(std::memcmp(c.r_crop, want, sizeof want) == 0);
        float rm[3];
        k::so3_mirror_lateral(c.r_crop, rm);
        const double pa = std::exp(double(k::gmm3_log_density(g, c.r_crop)));
        // The mirrored density in r's coordinates: times the Jacobian of
      // r -> rm, h(|r|) / h(|rm|).
      const double pb = std::exp(double(k::gmm3_log_density(gm, rm))) * haar_h(c.r_crop) / haar_h(rm);
        CHECK(c.log_lik == Approx(std::log(0.5 * pa + 0.5 * pb)).margin(1e-4));
        CHECK(std::isfinite(c.e_r));
      }
      // Point estimate: of the 2K component means (the mirrored pass's mapped
      // back), the one where the mixed density is highest.
      hbeo::Options po = o;
      po.mode = hbeo::Mode::kPointEstimate;
      Rig pa(po), pb(po);
      hbeo::Result ra, rb;
      REQUIRE(pa.est.estimate(v[0], hbeo::Budget{5}, seed, &ra) == Status::kOk);
      REQUIRE(pb.est.estimate(v[1], hbeo::Budget{5}, seed, &rb) == Status::kOk);
      CHECK(ra.steps_done == 1);
      // The mixed density of a view whose passes are (p0, p1), and its best
      // and second-best of the 2K means; the mirrored view's passes are this
      // view's swapped, so its candidates are these mirrored, but its density
      // carries the map's Jacobian (the lateral mirror does not keep the
      // rotation angle), so its answer is its own argmax, not always this
      // one's mirrored.
      auto mixed = [&](const k::Gmm3& p0, const k::Gmm3& p1, const float r[3]) {
        float rm[3];
        k::so3_mirror_lateral(r, rm);
        return std::log(0.5 * std::exp(double(k::gmm3_log_density(p0, r))) +
                        0.5 * std::exp(double(k::gmm3_log_density(p1, rm))) * haar_h(r) / haar_h(rm));
      };
      auto best_mean = [&](const k::Gmm3& p0, const k::Gmm3& p1, float out[3], double* gap) {
        double best = -1e300, second = -1e300;
        for (int j = 0; j < 2 * p0.k; ++j) {
          float rj[3];
          if (j < p0.k)
            std::memcpy(rj, p0.mean[j], sizeof rj);
          else
            k::so3_mirror_lateral(p1.mean[j - p0.k], rj);
          const double d = mixed(p0, p1, rj);
          if (d > best) {
            second = best;
            best = d;
            std::memcpy(out, rj, 3 * sizeof(float));
          } else if (d > second) {
            second = d;
          }
        }
        *gap = best - second;
        return best;
      };
      float want[3] = {0, 0, 0}, want_b[3] = {0, 0, 0};
      double gap = 0, gap_b = 0;
      const double best = best_mean(g, gm, want, &gap);
      const k::Gmm3 &gb = pb.est.frame().density.pass[0], &gbm = pb.est.frame().density.pass[1];
      const double best_b = best_mean(gb, gbm, want_b, &gap_b);
      CHECK(ra.top[0].log_lik == Approx(best).margin(1e-4));
      CHECK(rb.top[0].log_lik == Approx(best_b).margin(1e-4));
      if (gap > 1e-3 && gap_b > 1e-3) {
        ++point_decided;
        for (int a3 = 0; a3 < 3; ++a3) CHECK(ra.top[0].r_crop[a3] == Approx(want[a3]).margin(1e-5));
        for (int a3 = 0; a3 < 3; ++a3) CHECK(rb.top[0].r_crop[a3] == Approx(want_b[a3]).margin(1e-5));
        // The mirrored view's answer, mirrored back, is one of this view's
        // candidates, and its density there differs from this view's by the
        // Jacobian alone: ln b(m r) = ln a(r) - ln h(|r|) + ln h(|m r|).
        float back[3];
        k::so3_mirror_lateral(rb.top[0].r_crop, back);
        CHECK(std::log(haar_h(back)) - std::log(haar_h(rb.top[0].r_crop)) + best_b ==
              Approx(mixed(g, gm, back)).margin(1e-4));
      }
    }
    CHECK(point_decided >= 6);
  }
  SECTION("deterministic on every kernel variant; off by default") {
    Rig rig(o), plain;
    CHECK(plain.est.options().mirror_tta == false);
    const std::vector<uint64_t> ref = hashes_on_every_variant(rig.est, 20, 7);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      Frame f;
      REQUIRE(load_frame(kFrameNames[i], &f));
      CHECK(run_hash(plain.est, f.view(), 20, 7) != ref[i]);
      CHECK(plain.est.frame().density.pass[1].k == 0);
    }
  }
}
