// hbeo-firmware-demo: what a robot controller does with hbeo. One static
// arena sized by codegen, one estimator built once, then every frame under a
// fixed step budget. Everything after init runs without the heap.
//   hbeo-firmware-demo [--frames DIR] [--budget N] [--seed S] [--json]
//                      [--mode posterior|likelihood|point|uniform] [--means-first]
//                      [--mirror-tta]
#include <dirent.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "default_model.h"
#include "frame.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/so3.h"

namespace {

namespace model = hbeo::models::default_model;

alignas(64) uint8_t g_arena[model::kArenaBytes];
uint16_t g_depth[hbeo::demo::kFrameMaxW * hbeo::demo::kFrameMaxH];
uint8_t g_mask[hbeo::demo::kFrameMaxW * hbeo::demo::kFrameMaxH];

constexpr int kMaxFrames = 64;

// Accuracy bound of the committed frames (firmware_demo/frames/README.md):
// in the posterior mode at a budget of 100 or more, each committed frame's
// MAP error must stay within kErrBoundDeg (kErrBoundMirrorDeg with
// --mirror-tta), else the demo exits with code 3. Other modes, smaller
// budgets and other --frames folders are not checked.
constexpr float kErrBoundDeg = 30.0f;
constexpr float kErrBoundMirrorDeg = 45.0f;
constexpr int kExitOverBound = 3;
char g_names[kMaxFrames][256];

uint64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

int cmp_names(const void* a, const void* b) {
  return std::strcmp(static_cast<const char*>(a), static_cast<const char*>(b));
}

int usage(const char* why) {
  std::fprintf(stderr,
               "hbeo-firmware-demo: %s\n"
               "usage: hbeo-firmware-demo [--frames DIR] [--budget N] [--seed S] [--json]\n"
               "                          [--mode posterior|likelihood|point|uniform] [--means-first]\n"
               "                          [--mirror-tta]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  const char* dir = HBEO_DEMO_FRAMES_DIR;
  long budget = 100;
  unsigned long long seed = 1;
  bool json = false;
  hbeo::Options opt;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const bool has_value = i + 1 < argc;
    if (std::strcmp(a, "--frames") == 0 && has_value) {
      dir = argv[++i];
    } else if (std::strcmp(a, "--budget") == 0 && has_value) {
      char* end = nullptr;
      budget = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || budget < 1 || budget > 1000000) return usage("--budget must be 1..1000000");
    } else if (std::strcmp(a, "--seed") == 0 && has_value) {
      char* end = nullptr;
      seed = std::strtoull(argv[++i], &end, 10);
      if (*end != '\0') return usage("--seed must be an integer");
    } else if (std::strcmp(a, "--json") == 0) {
      json = true;
    } else if (std::strcmp(a, "--means-first") == 0) {
      opt.means_first = true;
    } else if (std::strcmp(a, "--mirror-tta") == 0) {
      opt.mirror_tta = true;
    } else if (std::strcmp(a, "--mode") == 0 && has_value) {
      const char* m = argv[++i];
      if (std::strcmp(m, "posterior") == 0) opt.mode = hbeo::Mode::kPosterior;
      else if (std::strcmp(m, "likelihood") == 0) opt.mode = hbeo::Mode::kLikelihood;
      else if (std::strcmp(m, "point") == 0) opt.mode = hbeo::Mode::kPointEstimate;
      else if (std::strcmp(m, "uniform") == 0) opt.mode = hbeo::Mode::kUniformSdf;
      else return usage("unknown --mode");
    } else if (std::strcmp(a, "--help") == 0 || std::strcmp(a, "-h") == 0) {
      usage("help");
      return 0;
    } else {
      return usage("unknown or incomplete argument");
    }
  }

  int n = 0;
  DIR* d = opendir(dir);
  if (d == nullptr) {
    std::fprintf(stderr, "hbeo-firmware-demo: cannot open frames directory %s\n", dir);
    return 1;
  }
  for (dirent* e; (e = readdir(d)) != nullptr && n < kMaxFrames;) {
    std::size_t len = std::strlen(e->d_name);
    if (len > 4 && std::strcmp(e->d_name + len - 4, ".hbf") == 0 && len < 200)
      std::snprintf(g_names[n++], sizeof g_names[0], "%s", e->d_name);
  }
  closedir(d);
  std::qsort(g_names, n, sizeof g_names[0], cmp_names);
  if (n == 0) {
    std::fprintf(stderr, "hbeo-firmware-demo: no .hbf frames in %s\n", dir);
    return 1;
  }

  static hbeo::Estimator est;
  hbeo::Status s = est.init(g_arena, sizeof g_arena, &model::kModel, opt);
  if (!hbeo::ok(s)) {
    std::fprintf(stderr, "hbeo-firmware-demo: init failed: %s (%s)\n", hbeo::status_message(s),
                 est.message());
    return 1;
  }
  if (json) {
    std::printf("{\"model\":\"%s\",\"arena_bytes\":%zu,\"isa\":\"%s\",\"budget\":%ld,\"seed\":%llu,\"frames\":[",
                model::kModel.name, sizeof g_arena,
                hbeo::kernels::isa_name(hbeo::kernels::isa_active()), budget, seed);
  } else {
    std::printf("hbeo firmware demo: model '%s', arena %zu bytes (static), kernels %s, budget %ld, seed %llu\n",
                model::kModel.name, sizeof g_arena,
                hbeo::kernels::isa_name(hbeo::kernels::isa_active()), budget, seed);
    std::printf("%-22s %-9s %5s %-30s %8s %6s %9s\n", "frame", "class", "p", "MAP axis-angle (deg)",
                "err(deg)", "steps", "ms");
  }
  int failures = 0, over_bound = 0;
  const bool check_bound = opt.mode == hbeo::Mode::kPosterior && budget >= 100 &&
                           std::strcmp(dir, HBEO_DEMO_FRAMES_DIR) == 0;
  const float bound = opt.mirror_tta ? kErrBoundMirrorDeg : kErrBoundDeg;
  for (int i = 0; i < n; ++i) {
    char path[1024];
    int len = std::snprintf(path, sizeof path, "%s/%s", dir, g_names[i]);
    if (len < 0 || len >= int(sizeof path)) {
      std::fprintf(stderr, "hbeo-firmware-demo: path too long in %s\n", dir);
      ++failures;
      continue;
    }
    hbeo::demo::FrameHeader fh;
    if (!hbeo::demo::read_frame(path, &fh, g_depth, g_mask, sizeof g_mask)) {
      std::fprintf(stderr, "hbeo-firmware-demo: bad frame file %s\n", path);
      ++failures;
      continue;
    }
    const hbeo::View view = hbeo::demo::frame_view(fh, g_depth, g_mask);
    hbeo::Budget b;
    b.steps = int(budget);
    hbeo::Result r;
    uint64_t t0 = now_ns();
    s = est.estimate(view, b, seed, &r);
    uint64_t t1 = now_ns();
    double ms = double(t1 - t0) * 1e-6;
    if (!hbeo::ok(s)) {
      std::fprintf(stderr, "hbeo-firmware-demo: %s: %s (%s)\n", fh.name, hbeo::status_message(s),
                   est.message());
      ++failures;
      continue;
    }
    float err = hbeo::kernels::so3_geodesic_deg(fh.R_gt, r.map.R);
    if (check_bound && !(err <= bound)) {
      std::fprintf(stderr, "hbeo-firmware-demo: %s: error %.2f deg above the bound %.0f deg (frames/README.md)\n",
                   fh.name, double(err), double(bound));
      ++over_bound;
    }
    const float k = 57.29577951f;
    const char* cls = model::kModel.class_names[r.class_id];
    if (json) {
      std::printf("%s{\"frame\":\"%s\",\"class\":\"%s\",\"class_prob\":%.6g,\"true_class\":\"%s\","
                  "\"map_r\":[%.7g,%.7g,%.7g],\"mle_r\":[%.7g,%.7g,%.7g],\"err_deg\":%.4f,"
                  "\"mle_err_deg\":%.4f,\"log_post\":%.7g,\"e_r\":%.7g,\"steps\":%d,\"ms\":%.3f,"
                  "\"hash\":\"%016llx\"}",
                  i ? "," : "", fh.name, cls, double(r.class_prob[r.class_id]),
                  fh.class_id < uint32_t(model::kModel.n_classes) ? model::kModel.class_names[fh.class_id] : "?",
                  double(r.map.r[0]), double(r.map.r[1]), double(r.map.r[2]), double(r.mle.r[0]),
                  double(r.mle.r[1]), double(r.mle.r[2]), double(err),
                  double(hbeo::kernels::so3_geodesic_deg(fh.R_gt, r.mle.R)),
                  double(r.top[0].log_post), double(r.top[0].e_r), r.steps_done, ms,
                  static_cast<unsigned long long>(hbeo::result_hash(r)));
    } else {
      char aa[64];
      std::snprintf(aa, sizeof aa, "(%7.2f, %7.2f, %7.2f)", double(r.map.r[0] * k),
                    double(r.map.r[1] * k), double(r.map.r[2] * k));
      std::printf("%-22s %-9s %5.2f %-30s %8.2f %6d %9.3f\n", fh.name, cls,
                  double(r.class_prob[r.class_id]), aa, double(err), r.steps_done, ms);
    }
  }
  if (json) std::printf("]}\n");
  if (failures != 0) return 1;
  return over_bound == 0 ? 0 : kExitOverBound;
}
