// Exact pruning (Estimator::step): the same top k, MAP and MLE bits as
// rendering every candidate, over every mode, option and top_k, on the demo
// frames seen orthographically and through a pinhole camera; pruned steps
// are reported and never enter the top k.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "runtime_test_util.h"

using hbeo::Status;
using namespace rt_test;

namespace {

struct Run {
  uint64_t hash;
  int pruned, steps;
};

Run run(const hbeo::Options& o, const hbeo::View& v, int budget, uint64_t seed,
        std::vector<hbeo::Candidate>* drawn) {
  Arena arena(model::kArenaBytes);
  hbeo::Estimator est;
  REQUIRE(est.init(arena.base, arena.size, &model::kModel, o) == Status::kOk);
  REQUIRE(est.begin(v, seed, budget) == Status::kOk);
  drawn->clear();
  for (int i = 0; i < budget; ++i) {
    hbeo::Candidate c;
    REQUIRE(est.step(&c) == Status::kOk);
    drawn->push_back(c);
  }
  const hbeo::Result& r = est.result();
  REQUIRE(r.status == Status::kOk);
  for (int i = 0; i < r.n_top; ++i) CHECK(r.top[i].scored);
  CHECK(r.mle_candidate.scored == (o.mode != hbeo::Mode::kLikelihood));
  return Run{hbeo::result_hash(r), r.steps_pruned, r.steps_done};
}

}  // namespace

TEST_CASE("exact pruning gives the bits of rendering every candidate") {
  long pruned = 0, steps = 0, pruned_paper = 0, steps_paper = 0;
  int views = 0;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    for (int persp = 0; persp < 2; ++persp)
      for (int variant = 0; variant < 8; ++variant) {
        hbeo::Options o = variant == 5 ? hbeo::Options::recommended() : hbeo::Options::paper();
        o.top_k = variant == 1 ? 1 : variant == 2 ? 16 : 8;
        if (variant == 3) o.depth_residual = true;
        if (variant == 4) o.mode = hbeo::Mode::kUniformSdf;
        // A large eps makes the prior's bound -w ln(eps) tight, so pruning
        // happens and its exactness is tested (at the paper's eps = 1 the
        // bound is 0, loose by about 4 ln e_R, and almost nothing is pruned).
        if (variant >= 6) o.prior_eps = 1e8f;
        if (variant == 7) o.top_k = 1;
        o.perspective = persp == 1;
        hbeo::View v = f.view();
        for (uint64_t seed = 1; seed <= 2; ++seed) {
          INFO(name << " variant " << variant << " perspective " << persp << " seed " << seed);
          std::vector<hbeo::Candidate> a, b;
          o.prune = true;
          const Run with = run(o, v, 60, seed, &a);
          o.prune = false;
          const Run without = run(o, v, 60, seed, &b);
          CHECK(with.hash == without.hash);
          CHECK(without.pruned == 0);
          // A pruned step's candidate says so; the others are the same bits.
          int np = 0;
          for (std::size_t i = 0; i < a.size(); ++i) {
            if (!a[i].scored) {
              ++np;
              CHECK(a[i].e_r == -1.0f);
              // Its rendered score is within the bound that pruned it.
              const float start = o.mode == hbeo::Mode::kUniformSdf ? 0.0f : b[i].log_lik;
              CHECK(b[i].log_post <= start - o.sdf_weight * std::log(o.prior_eps) + 1e-3f);
              continue;
            }
            CHECK(std::memcmp(&a[i], &b[i], sizeof(float) * 6 + sizeof(int)) == 0);
          }
          CHECK(np == with.pruned);
          pruned += with.pruned;
          steps += with.steps;
          if (variant == 0) {
            pruned_paper += with.pruned;
            steps_paper += with.steps;
          }
          ++views;
        }
      }
  }
  std::printf("pruning: %ld of %ld steps (%.1f %%) over %d runs of the demo frames; "
              "paper options: %ld of %ld\n",
              pruned, steps, 100.0 * double(pruned) / double(steps), views, pruned_paper,
              steps_paper);
  CHECK(pruned > 0);  // the test would prove nothing if nothing were pruned
}
