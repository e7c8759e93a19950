// Parallel steps (Options::workers, a caller's parallel_for): the same result
// bits as the serial loop for every worker count, hook and task order; each
// worker in its own planned scratch; the deadline read before every batch.
#include <catch2/catch.hpp>

#include <cstring>
#include <thread>
#include <vector>

#include "runtime_test_util.h"

using namespace rt_test;
using hbeo::Status;

namespace {

// A thread per worker; worker w runs the indices w, w + W, ...
void thread_for(void* ctx, int n, hbeo::ParallelTask task, void* task_ctx) {
  const int W = *static_cast<int*>(ctx);
  std::vector<std::thread> t;
  for (int w = 0; w < W && w < n; ++w)
    t.emplace_back([=] {
      for (int i = w; i < n; i += W) task(task_ctx, i, w);
    });
  for (auto& th : t) th.join();
}

// Serial, last index first, workers scattered: order and worker choice must
// not matter.
void reverse_for(void* ctx, int n, hbeo::ParallelTask task, void* task_ctx) {
  const int W = *static_cast<int*>(ctx);
  for (int i = n - 1; i >= 0; --i) task(task_ctx, i, (i * 5 + 3) % W);
}

uint64_t hash_with_completion(const hbeo::Result& r) {
  uint64_t h = hbeo::result_hash(r);
  for (int i = 0; i < r.n_top; ++i) {
    uint32_t b;
    std::memcpy(&b, &r.top[i].completion, 4);
    h = (h ^ b) * 0x100000001b3ull;
  }
  return h;
}

}  // namespace

TEST_CASE("parallel steps: the serial loop's bits for every worker count") {
  Frame frames[4];
  for (int i = 0; i < 4; ++i) REQUIRE(load_frame(kFrameNames[i], &frames[i]));
  const auto& m = model::kModel;
  struct Config {
    const char* name;
    hbeo::Options o;
  };
  std::vector<Config> configs;
  configs.push_back({"defaults", hbeo::Options()});
  configs.push_back({"paper", hbeo::Options::paper()});
  hbeo::Options p = hbeo::Options::paper();
  p.perspective = true;
  p.depth_residual = true;
  p.top_k = 3;
  configs.push_back({"paper + perspective + depth, top 3", p});
  hbeo::Options np = hbeo::Options::paper();
  np.prune = false;
  configs.push_back({"paper, no pruning", np});
  hbeo::Options u = hbeo::Options::paper();
  u.mode = hbeo::Mode::kUniformSdf;
  configs.push_back({"uniform", u});
  hbeo::Options pm = hbeo::Options::paper();
  pm.mirror_tta = true;
  configs.push_back({"paper + mirror", pm});
  hbeo::Options pc = hbeo::Options::paper();
  pc.completion = true;
  configs.push_back({"paper + completion", pc});
  hbeo::Options dn = hbeo::Options();
  dn.completion = false;
  configs.push_back({"defaults without completion", dn});

  for (const Config& c : configs) {
    uint64_t serial[4];
    {
      Arena a(hbeo::arena_bytes(m));
      hbeo::Estimator est;
      REQUIRE(est.init(a.base, a.size, &m, c.o) == Status::kOk);
      for (int f = 0; f < 4; ++f) {
        hbeo::Result r;
        REQUIRE(est.estimate(frames[f].view(), hbeo::Budget{37}, 5, &r) == Status::kOk);
        serial[f] = hash_with_completion(r);
      }
    }
    for (int W : {2, 3, 4, 8})
      for (hbeo::ParallelFor hook : {&thread_for, &reverse_for}) {
        INFO(c.name << ", " << W << " workers, " << (hook == &thread_for ? "threads" : "reverse"));
        int ctx = W;
        hbeo::Options o = c.o;
        o.workers = W;
        o.parallel_for = hook;
        o.parallel_ctx = &ctx;
        const std::size_t bytes = hbeo::arena_bytes(m, hbeo::Backend::kReference, W);
        CHECK(bytes >= hbeo::arena_bytes(m));  // the layers' bytes are free during the steps
        Arena a(bytes);
        hbeo::Estimator est;
        REQUIRE(est.init(a.base, a.size, &m, o) == Status::kOk);
        for (int f = 0; f < 4; ++f) {
          hbeo::Result r;
          REQUIRE(est.estimate(frames[f].view(), hbeo::Budget{37}, 5, &r) == Status::kOk);
          CHECK(hash_with_completion(r) == serial[f]);
          CHECK(r.steps_done == 37);
        }
        CHECK(a.guard_intact());
      }
  }
}

TEST_CASE("parallel steps: the deadline is read before every batch") {
  Frame f;
  REQUIRE(load_frame(kFrameNames[2], &f));
  const auto& m = model::kModel;
  int W = 4;
  hbeo::Options o = hbeo::Options::paper();
  o.workers = W;
  o.parallel_for = &reverse_for;
  o.parallel_ctx = &W;
  Arena a(hbeo::arena_bytes(m, hbeo::Backend::kReference, W));
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &m, o) == Status::kOk);
  CountingClock clock;  // three batches run, the fourth read finds the deadline passed
  hbeo::Result r;
  CHECK(est.estimate(f.view(), clock.budget(100, 4), 1, &r) == Status::kDeadline);
  CHECK(r.status == Status::kDeadline);
  CHECK(r.steps_done == 3 * W);
  CHECK(clock.reads == 4);
  // The same first 12 steps as a serial run with budget 12.
  hbeo::Estimator serial;
  Arena a1(hbeo::arena_bytes(m));
  REQUIRE(serial.init(a1.base, a1.size, &m, hbeo::Options::paper()) == Status::kOk);
  hbeo::Result s;
  REQUIRE(serial.estimate(f.view(), hbeo::Budget{12}, 1, &s) == Status::kOk);
  CHECK(std::memcmp(s.top, r.top, sizeof(hbeo::Candidate) * std::size_t(s.n_top)) == 0);
}

TEST_CASE("parallel steps: init refuses what it cannot serve") {
  const auto& m = model::kModel;
  int W = 2;
  Arena big(hbeo::arena_bytes(m, hbeo::Backend::kReference, hbeo::kMaxWorkers));
  hbeo::Estimator est;
  hbeo::Options o = hbeo::Options::paper();
  o.workers = 0;
  CHECK(est.init(big.base, big.size, &m, o) == Status::kInvalidArgument);
  o.workers = hbeo::kMaxWorkers + 1;
  CHECK(est.init(big.base, big.size, &m, o) == Status::kInvalidArgument);
  o.workers = 2;  // no hook
  CHECK(est.init(big.base, big.size, &m, o) == Status::kInvalidArgument);
  CHECK(std::string(est.message()).find("parallel_for") != std::string::npos);
  o.parallel_for = &reverse_for;
  o.parallel_ctx = &W;
  o.workers = hbeo::kMaxWorkers;
  REQUIRE(hbeo::arena_bytes(m, hbeo::Backend::kReference, hbeo::kMaxWorkers) > hbeo::arena_bytes(m));
  CHECK(est.init(big.base, hbeo::arena_bytes(m), &m, o) == Status::kScratchTooSmall);
  CHECK(est.init(big.base, big.size, &m, o) == Status::kOk);
  CHECK(hbeo::arena_bytes(m, hbeo::Backend::kReference, 0) == 0);
  CHECK(hbeo::arena_bytes(m, hbeo::Backend::kReference, hbeo::kMaxWorkers + 1) == 0);
  hbeo::ArenaPlan plan;
  REQUIRE(hbeo::plan_arena(m, hbeo::Backend::kReference, &plan, 3) == Status::kOk);
  CHECK(plan.bytes(hbeo::kBufWorkers) >= 2 * plan.worker_bytes);
}
