// Raycaster and input adapter timings on a voxelised car-like solid (a body
// box with a cabin box on top) at random rotations, one thread.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/raycast.h"

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

// Car-like solid in [-0.5, 0.5]^3: +X front, +Y up (image-down is camera +Y,
// but only the shape matters here).
std::vector<uint8_t> car_grid(int g) {
  std::vector<uint8_t> occ(static_cast<size_t>(g) * g * g, 0);
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const float px = (x + 0.5f) / g - 0.5f, py = (y + 0.5f) / g - 0.5f,
                    pz = (z + 0.5f) / g - 0.5f;
        const bool body = std::fabs(px) <= 0.5f && py >= -0.2f && py <= 0.02f &&
                          std::fabs(pz) <= 0.22f;
        const bool cabin = px >= -0.3f && px <= 0.15f && py > 0.02f && py <= 0.2f &&
                           std::fabs(pz) <= 0.19f;
        occ[(static_cast<size_t>(z) * g + y) * g + x] = body || cabin;
      }
  return occ;
}

struct Rotations {
  static constexpr int kN = 64;
  float R[kN][9];
  Rotations() {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    for (auto& M : R) {
      double q[4], s = 0;
      for (double& v : q) { v = n(rng); s += v * v; }
      s = std::sqrt(s);
      const double w = q[0] / s, x = q[1] / s, y = q[2] / s, z = q[3] / s;
      const double m[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                           2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                           2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
      for (int i = 0; i < 9; ++i) M[i] = static_cast<float>(m[i]);
    }
  }
};

const VoxelGrid& car32() {
  static VoxelGrid grid;
  static bool built = false;
  if (!built) {
    auto occ = car_grid(32);
    voxel_grid_build_u8(occ.data(), 32, &grid);
    built = true;
  }
  return grid;
}

void BM_ortho(benchmark::State& state, bool with_depth) {
  const VoxelGrid& grid = car32();
  static Rotations rots;
  static float depth[64 * 64];
  static uint8_t sil[64 * 64];
  OrthoFit fit;
  int i = 0;
  for (auto _ : state) {
    raycast_ortho_fitted(grid, rots.R[i++ % Rotations::kN], 64, 0.1f,
                         with_depth ? depth : nullptr, sil, &fit);
    benchmark::DoNotOptimize(sil);
    benchmark::ClobberMemory();
  }
}

void BM_pinhole(benchmark::State& state) {
  const VoxelGrid& grid = car32();
  static Rotations rots;
  static float depth[64 * 64];
  static uint8_t sil[64 * 64];
  const float t[3] = {0.f, 0.f, 2.0f};
  const Intrinsics K{70.f, 70.f, 32.f, 32.f};  // the object fills most of the view
  int i = 0;
  for (auto _ : state) {
    raycast_pinhole(grid, rots.R[i++ % Rotations::kN], t, 1.0f, K, 64, 64, depth, sil);
    benchmark::DoNotOptimize(sil);
    benchmark::ClobberMemory();
  }
}

// rectify: adapt_view and then rectify_view on its box (Options::rectify's
// begin() cost), against adapt_view alone. scale 0.45: the car 1.5 m away
// (12 k object pixels, every one rectified); 1.1: the same car 2.2x as large
// (about 60 k, sampled every second pixel of every second row).
void BM_adapter(benchmark::State& state, bool rectify, float scale) {
  // A 640x480 view of the car 1.5 m away, rendered once.
  const VoxelGrid& grid = car32();
  static Rotations rots;
  static float depth[640 * 480];
  static uint8_t mask[640 * 480];
  const float t[3] = {0.1f, -0.05f, 1.5f};
  const Intrinsics K{525.f, 525.f, 319.5f, 239.5f};
  raycast_pinhole(grid, rots.R[3], t, scale, K, 640, 480, depth, mask);
  DepthImage img;
  img.width = 640;
  img.height = 480;
  img.depth_m = depth;
  img.mask = mask;
  const Camera cam{525.f, 525.f, 319.5f, 239.5f, 0};
  AdapterParams p;
  static float crop[64 * 64];
  static uint8_t crop_mask[64 * 64];
  static float rcrop[64 * 64];
  static uint8_t rmask[64 * 64];
  AdapterInfo info;
  RectifyInfo ri;
  for (auto _ : state) {
    adapt_view(img, cam, p, crop, crop_mask, &info);
    if (rectify) rectify_view(img, cam, p, info, rcrop, rmask, &ri);
    benchmark::DoNotOptimize(crop);
    benchmark::DoNotOptimize(rcrop);
    benchmark::ClobberMemory();
  }
  state.counters["mask_px"] = info.mask_pixels;
  if (rectify) state.counters["stride"] = ri.stride;
}

}  // namespace

BENCHMARK_CAPTURE(BM_ortho, depth, true)->Name("raycast/ortho/32to64");
BENCHMARK_CAPTURE(BM_ortho, sil, false)->Name("raycast/ortho_sil/32to64");
BENCHMARK(BM_pinhole)->Name("raycast/pinhole/32to64");
BENCHMARK_CAPTURE(BM_adapter, plain, false, 0.45f)->Name("adapter/640x480");
BENCHMARK_CAPTURE(BM_adapter, rectify, true, 0.45f)->Name("adapter/640x480_rectify");
BENCHMARK_CAPTURE(BM_adapter, plain_near, false, 1.1f)->Name("adapter/640x480_near");
BENCHMARK_CAPTURE(BM_adapter, rectify_near, true, 1.1f)->Name("adapter/640x480_near_rectify");
BENCHMARK_MAIN();
