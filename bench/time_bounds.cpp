// hbeo-time-bounds: how long one anytime step takes, and whether a deadline
// is kept to within one step (docs/runtime.md, "Time bounds").
//
//   build/<dir>/bench/hbeo-time-bounds [--seeds N] [--estimates N] [--no-load]
//
// 1. Step times: the committed demo frames, each as its pinhole frame and as
//    an orthographic view of the same pixels (fx = frame fx / object distance),
//    for each configuration (posterior, + depth_residual, + mirror_tta,
//    + perspective, the defaults with their completion and refinement phases); every step()
//    timed alone with CLOCK_MONOTONIC, at least
//    10^4 steps per configuration (N = 100 per view and seed). begin() is
//    timed too. Median, p99 and worst case are printed.
//    Each step's thread CPU time (CLOCK_THREAD_CPUTIME_ID) is recorded too.
// 2. Deadlines: at least 10^3 estimate() calls per clock with a large step
//    budget and a deadline 2..10 ms after the call (the defaults: budget 100,
//    deadline 2..40 ms, so it falls before, inside and after the completion
//    phase; "finished first" counts the estimates the budget ended, whose
//    overshoot is negative), while a busy thread spins
//    (background load), each call's overshoot (return time minus deadline;
//    minus the end of begin() when begin() itself ended past the deadline,
//    since begin() is outside it) compared with the worst step of its
//    configuration from 1. on the same clock:
//    a. the deadline clock is the thread's CPU clock (CLOCK_THREAD_CPUTIME_ID),
//       which is what the algorithmic bound is about: the estimator reads the
//       clock before every step and starts none after the deadline, so it
//       returns within deadline + one step of its own compute. The clock
//       handed over also records each step's CPU time (the interval between
//       two reads) and the number of reads; the worst step of the bound is the
//       worst of 1. or of these runs (one step's CPU time under load can
//       exceed every step of 1.), and the clock must be read once per step.
//    b. the deadline clock is CLOCK_MONOTONIC (wall), which also counts the
//       time the thread spends preempted, so on a loaded or shared core it
//       overshoots by whatever the scheduler takes; compared with 1.'s worst
//       wall-clock step.
// Exit code: 3 only when an estimate of 2a came back later than deadline +
// the worst step's CPU time, or the clock was not read before every step (a
// regression in the estimator); 2b's misses are reported, not failed, since
// on a shared host they are preemption, not the estimator. 1 on an error,
// 2 on bad arguments.
// Single-threaded estimator; the load thread only burns CPU.
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "default_model.h"
#include "frame.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/isa.h"

namespace {

namespace model = hbeo::models::default_model;

uint64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}
uint64_t thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

// The deadline clock handed to estimate(): reads `read` and keeps, per
// estimate, the number of reads and the longest interval between two reads.
// run() reads the clock before every step, so each interval is one step (and
// one clock read); the last read is the one that found the deadline passed.
struct ClockProbe {
  uint64_t (*read)() = now_ns;
  uint64_t first = 0, prev = 0, max_step = 0;
  int reads = 0;
};
uint64_t probe_clock(void* ctx) {
  ClockProbe* p = static_cast<ClockProbe*>(ctx);
  const uint64_t t = p->read();
  if (p->reads == 0) p->first = t;
  else p->max_step = std::max(p->max_step, t - p->prev);
  p->prev = t;
  ++p->reads;
  return t;
}
void print_loadavg(const char* when) {
  char buf[128] = {0};
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fgets(buf, sizeof buf, f) == nullptr) buf[0] = 0;
    std::fclose(f);
  }
  std::printf("load average %s: %s", when, buf[0] ? buf : "?\n");
}

struct FrameData {
  std::string name;
  hbeo::demo::FrameHeader h{};
  std::vector<uint16_t> depth;
  std::vector<uint8_t> mask;
};

struct Config {
  const char* name;
  hbeo::Options opt = hbeo::Options::paper();
  // 2.: the step budget and the deadline range. A configuration with the
  // completion phase gets a budget of 100 and deadlines that fall before,
  // inside and after that phase; the others a budget no deadline lets end.
  int budget = 1000000;
  uint64_t delay_max_ns = 10000000;
};

struct Stats {
  double median = 0, p99 = 0, worst = 0;
  std::size_t n = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, std::size_t(double(v.size()) * 0.99))];
  s.worst = v.back();
  return s;
}

alignas(64) uint8_t g_arena[model::kArenaBytes];

}  // namespace

int main(int argc, char** argv) {
  int seeds = 13;        // 13 seeds x 8 views x 100 steps = 10 400 steps per configuration
  int estimates = 250;   // per configuration: 4 x 250 = 1 000
  bool load = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) seeds = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--estimates") == 0 && i + 1 < argc) estimates = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--no-load") == 0) load = false;
    else {
      std::fprintf(stderr, "usage: hbeo-time-bounds [--seeds N] [--estimates N] [--no-load]\n");
      return 2;
    }
  }
  if (seeds < 1 || estimates < 1) return 2;

  const char* names[] = {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25", "sofa_az300_el15"};
  const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
  std::vector<FrameData> frames;
  for (const char* n : names) {
    FrameData f;
    f.name = n;
    f.depth.assign(cap, 0);
    f.mask.assign(cap, 0);
    const std::string path = std::string(HBEO_FRAMES_DIR) + "/" + n + ".hbf";
    if (!hbeo::demo::read_frame(path.c_str(), &f.h, f.depth.data(), f.mask.data(), cap)) {
      std::fprintf(stderr, "hbeo-time-bounds: cannot read %s\n", path.c_str());
      return 1;
    }
    frames.push_back(std::move(f));
  }
  // Views: each frame as recorded (pinhole) and orthographic.
  struct ViewRef {
    hbeo::View v;
    bool ortho;
  };
  std::vector<ViewRef> views;
  for (const FrameData& f : frames) {
    hbeo::View v = hbeo::demo::frame_view(f.h, f.depth.data(), f.mask.data());
    views.push_back({v, false});
    const float z = f.h.t_gt[2] > 0.1f ? f.h.t_gt[2] : 1.0f;
    v.camera = hbeo::kernels::Camera{f.h.fx / z, f.h.fy / z, 0.0f, 0.0f, 1};
    views.push_back({v, true});
  }

  std::vector<Config> configs;
  {
    hbeo::Options o = hbeo::Options::paper();
    configs.push_back({"posterior", o});
    o.depth_residual = true;
    configs.push_back({"+depth_residual", o});
    o = hbeo::Options::paper();
    o.mirror_tta = true;
    configs.push_back({"+mirror_tta", o});
    o = hbeo::Options::paper();
    o.perspective = true;
    configs.push_back({"+perspective", o});
    configs.push_back({"default (Options())", hbeo::Options(), 100, 40000000});
  }

  std::printf("hbeo-time-bounds: model '%s', kernels %s, reference backend, one estimator thread\n",
              model::kModel.name, hbeo::kernels::isa_name(hbeo::kernels::isa_active()));
  std::printf("\n1. step() and begin(): %d seeds x %zu views x 100 steps per configuration, no load\n\n",
              seeds, views.size());
  print_loadavg("before");
  std::printf("\nwall clock (CLOCK_MONOTONIC; includes preemption) and, in brackets, the thread's CPU time\n\n");
  std::printf("| configuration | views | steps | step median | step p99 | step worst | begin median | begin worst |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::vector<double> worst_step(configs.size(), 0.0), worst_cpu(configs.size(), 0.0),
      begin_med(configs.size(), 0.0);
  hbeo::Estimator est;
  for (std::size_t c = 0; c < configs.size(); ++c) {
    if (!hbeo::ok(est.init(g_arena, sizeof g_arena, &model::kModel, configs[c].opt))) {
      std::fprintf(stderr, "hbeo-time-bounds: init failed: %s\n", est.message());
      return 1;
    }
    std::vector<double> step_all, begin_all, cpu_all;
    for (int kind = 0; kind < 2; ++kind) {
      std::vector<double> st, bt, ct;
      for (int s = 0; s < seeds; ++s)
        for (const ViewRef& vr : views) {
          if (vr.ortho != (kind == 1)) continue;
          uint64_t t0 = now_ns();
          if (!hbeo::ok(est.begin(vr.v, uint64_t(s + 1), 100))) {
            std::fprintf(stderr, "hbeo-time-bounds: begin failed: %s\n", est.message());
            return 1;
          }
          bt.push_back(double(now_ns() - t0) * 1e-3);
          // 100 sampling steps, then (defaults) the completion phase's and the refinement's.
          for (int i = 0;; ++i) {
            const uint64_t c0 = thread_cpu_ns();
            t0 = now_ns();
            const hbeo::Status r = est.step();
            const uint64_t t1 = now_ns();
            const uint64_t c1 = thread_cpu_ns();
            if (r == hbeo::Status::kBudgetExhausted && i >= 100) break;
            if (!hbeo::ok(r)) return 1;
            st.push_back(double(t1 - t0) * 1e-3);
            ct.push_back(double(c1 - c0) * 1e-3);
          }
        }
      const Stats a = stats(st), b = stats(bt), cc = stats(ct);
      std::printf("| %s | %s | %zu | %.1f µs (%.1f) | %.1f µs (%.1f) | %.1f µs (%.1f) | %.0f µs | %.0f µs |\n",
                  configs[c].name, kind ? "orthographic" : "pinhole", a.n, a.median, cc.median, a.p99, cc.p99,
                  a.worst, cc.worst, b.median, b.worst);
      step_all.insert(step_all.end(), st.begin(), st.end());
      cpu_all.insert(cpu_all.end(), ct.begin(), ct.end());
      begin_all.insert(begin_all.end(), bt.begin(), bt.end());
    }
    const Stats a = stats(step_all), b = stats(begin_all), cc = stats(cpu_all);
    std::printf("| %s | both | %zu | %.1f µs (%.1f) | %.1f µs (%.1f) | **%.1f µs** (%.1f) | %.0f µs | %.0f µs |\n",
                configs[c].name, a.n, a.median, cc.median, a.p99, cc.p99, a.worst, cc.worst, b.median, b.worst);
    worst_step[c] = a.worst;
    worst_cpu[c] = cc.worst;
    begin_med[c] = b.median;
  }

  std::atomic<bool> stop{false};
  std::thread busy;
  if (load)
    busy = std::thread([&stop] {
      volatile uint64_t x = 1;
      while (!stop.load(std::memory_order_relaxed)) x = x * 6364136223846793005ull + 1442695040888963407ull;
    });
  std::printf("\n2. estimate() with a deadline 2..10 ms after the call (budget 10^6 steps; the defaults: 2..40 ms, "
              "budget 100), %d estimates per "
              "configuration and clock, %s\n",
              estimates, load ? "a busy thread spinning beside it" : "no load");
  // Clock 0: the thread's CPU clock (the bound, checked); clock 1: wall clock (reported).
  struct Row {
    Stats over;
    double worst1 = 0;    // worst step of 1. on this clock
    double worst_run = 0; // worst step seen by the clock reads in 2., same clock
    int within1 = 0;      // overshoot <= worst1
    int within = 0;       // overshoot <= max(worst1, worst_run)
    int begin_late = 0;   // begin() itself ended past the deadline
    int bad_reads = 0;    // the clock was not read before every step
    int finished = 0;     // ended by the budget before the deadline (kOk)
  };
  std::vector<Row> rows[2];
  for (std::size_t c = 0; c < configs.size(); ++c) {
    if (!hbeo::ok(est.init(g_arena, sizeof g_arena, &model::kModel, configs[c].opt))) return 1;
    for (int clk = 0; clk < 2; ++clk) {
      uint64_t (*read)() = clk == 0 ? thread_cpu_ns : now_ns;
      uint64_t lcg = 12345;  // the same deadlines for both clocks
      Row row;
      row.worst1 = clk == 0 ? worst_cpu[c] : worst_step[c];
      std::vector<double> over;
      for (int i = 0; i < estimates; ++i) {
        lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
        const uint64_t delay_ns =
            2000000ull + (lcg >> 33) % (configs[c].delay_max_ns - 2000000ull);  // 2 ms .. delay_max
        const ViewRef& vr = views[std::size_t(i) % views.size()];
        ClockProbe probe;
        probe.read = read;
        hbeo::Budget b;
        b.steps = configs[c].budget;
        b.clock = probe_clock;
        b.clock_ctx = &probe;
        const uint64_t t0 = read();
        b.deadline_ns = t0 + delay_ns;
        hbeo::Result r;
        const hbeo::Status s = est.estimate(vr.v, b, uint64_t(i + 1), &r);
        const uint64_t t1 = read();
        // kOk: the budget (and the later phases) ended before the deadline.
        if (s != hbeo::Status::kDeadline && !(s == hbeo::Status::kOk && configs[c].budget < 1000000)) {
          std::fprintf(stderr, "hbeo-time-bounds: estimate returned %s (%s)\n", hbeo::status_message(s),
                       est.message());
          return 1;
        }
        if (s == hbeo::Status::kOk) ++row.finished;
        if (probe.reads !=
            r.steps_done + r.completion_steps + r.retrieval_steps + r.refine_steps +
                (s == hbeo::Status::kDeadline ? 1 : 0))
          ++row.bad_reads;
        // begin() is outside the deadline (the clock is read from the first
        // step on): when it ends past the deadline, count from its end.
        uint64_t from = b.deadline_ns;
        if (probe.reads > 0 && probe.first >= b.deadline_ns) {
          from = probe.first;
          ++row.begin_late;
        }
        const double o = (double(t1) - double(from)) * 1e-3;
        over.push_back(o);
        row.worst_run = std::max(row.worst_run, double(probe.max_step) * 1e-3);
      }
      const double bound = clk == 0 ? std::max(row.worst1, row.worst_run) : row.worst1;
      for (const double o : over) {
        row.within1 += o <= row.worst1;
        row.within += o <= bound;
      }
      row.over = stats(over);
      rows[clk].push_back(row);
    }
  }
  const char* title[2] = {
      "a. deadline on the thread's CPU clock (CLOCK_THREAD_CPUTIME_ID): overshoot and steps in CPU time (checked: "
      "overshoot <= the worst step of 1. or of these runs, clock read before every step)",
      "b. deadline on the wall clock (CLOCK_MONOTONIC): overshoot and steps in wall time, preemption included "
      "(reported, not checked)"};
  int total[2] = {0, 0}, total_within[2] = {0, 0}, total_within1[2] = {0, 0}, bad_reads = 0;
  for (int clk = 0; clk < 2; ++clk) {
    std::printf("\n%s\n\n", title[clk]);
    std::printf("| configuration | estimates | overshoot median | overshoot p99 | overshoot max | worst step (1.) | "
                "within deadline + worst step (1.) | worst step (2., clock reads) | begin() past deadline | "
                "finished first |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const Row& w = rows[clk][c];
      std::printf("| %s | %zu | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %d / %zu | %.1f µs | %d | %d |\n",
                  configs[c].name, w.over.n, w.over.median, w.over.p99, w.over.worst, w.worst1, w.within1,
                  w.over.n, w.worst_run, w.begin_late, w.finished);
      total[clk] += int(w.over.n);
      total_within[clk] += w.within;
      total_within1[clk] += w.within1;
      if (clk == 0) bad_reads += w.bad_reads;
    }
  }
  stop = true;
  if (busy.joinable()) busy.join();
  std::printf("\nCPU clock: %d / %d estimates within deadline + the worst step of 1., %d / %d within deadline + "
              "the worst step of 1. or of these runs (the bound; exit code 3 if not all)%s\n",
              total_within1[0], total[0], total_within[0], total[0],
              bad_reads ? "; the clock was not read before every step" : "");
  std::printf("wall clock: %d / %d estimates within deadline + the worst step of 1. (preemption included; "
              "not checked)\n",
              total_within1[1], total[1]);
  print_loadavg("after");
  return total_within[0] == total[0] && bad_reads == 0 ? 0 : 3;
}
