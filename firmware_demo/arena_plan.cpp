// hbeo-arena-plan: prints the default model's arena plan (estimator.h) as a
// markdown table, every buffer with its bytes, offset and lifetime; the
// table in docs/runtime.md ("Memory layout") is its output.
//   hbeo-arena-plan [x] [--workers W]    x: the XNNPACK backend's plan
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "default_model.h"
#include "hbeo/estimator.h"

namespace {

const char* phase_name(const hbeo::ArenaPlan& p, int ph, char* buf, int n) {
  if (ph == hbeo::kPhaseAdapt) return "adapt";
  if (ph == p.phase_decode) return "decode";
  if (ph == p.phase_input) return "input SDF";
  if (ph == p.phase_steps) return "steps";
  if (ph == p.phase_refine) return "refinement";
  std::snprintf(buf, n, "layer %d", ph - hbeo::kPhaseLayer0);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  namespace model = hbeo::models::default_model;
  bool xnn = false;
  int workers = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "x") == 0) {
      xnn = true;
    } else if (std::strcmp(argv[i], "--workers") == 0 && i + 1 < argc) {
      workers = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: hbeo-arena-plan [x] [--workers W]\n");
      return 2;
    }
  }
  hbeo::ArenaPlan p;
  if (!hbeo::ok(hbeo::plan_arena(model::kModel, xnn ? hbeo::Backend::kXnnpack
                                                   : hbeo::Backend::kReference, &p, workers))) {
    std::fprintf(stderr, "hbeo-arena-plan: plan_arena failed%s\n",
                 xnn ? " (a build without XNNPACK?)" : " (workers outside 1..8?)");
    return 1;
  }
  std::printf("| buffer | bytes | offset | lives from | to |\n|---|---:|---:|---|---|\n");
  for (int i = 0; i < hbeo::kArenaBufs; ++i) {
    const hbeo::ArenaBuffer& b = p.buf[i];
    if (b.name == nullptr) continue;
    char f[32], l[32];
    const int layer = i - hbeo::kBufLayer0;
    if (layer >= 0)
      std::printf("| %s %d | %zu | %zu | %s | %s |\n", b.name, layer, b.bytes, b.offset,
                  phase_name(p, b.first, f, 32), phase_name(p, b.last, l, 32));
    else
      std::printf("| %s | %zu | %zu | %s | %s |\n", b.name, b.bytes, b.offset,
                  phase_name(p, b.first, f, 32), phase_name(p, b.last, l, 32));
  }
  std::size_t sum = 0;
  for (const hbeo::ArenaBuffer& b : p.buf) sum += b.name != nullptr ? b.bytes : 0;
  std::printf("\narena %zu bytes (%.3f MiB); the buffers add up to %zu bytes\n", p.total,
              double(p.total) / 1048576.0, sum);
  return 0;
}
