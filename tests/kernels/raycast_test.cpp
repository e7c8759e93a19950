// Raycaster against its brute-force references: fitted box bit for bit,
// silhouettes exact except tie pixels (rays within kEps of a voxel face or
// edge, counted and bounded), depth within kDepthTol, every ISA variant equal
// bit for bit to the scalar path.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/raycast.h"

using namespace hbeo;
using namespace hbeo::kernels;

// Per-pixel checks: Catch's bookkeeping only on failure (keeps qemu runs short).
#define REQUIRE_FAST(...) \
  do {                    \
    if (!(__VA_ARGS__)) REQUIRE(__VA_ARGS__); \
  } while (0)

namespace {

constexpr float kEps = 2e-5f;       // tie band around voxel faces, object units
constexpr float kDepthTol = 1e-4f;  // depth tolerance, object units / metres

void random_rotation(std::mt19937& rng, float R[9]) {
  std::normal_distribution<double> n(0.0, 1.0);
  double q[4], s = 0;
  for (double& v : q) { v = n(rng); s += v * v; }
  s = std::sqrt(s);
  const double w = q[0] / s, x = q[1] / s, y = q[2] / s, z = q[3] / s;
  const double M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                       2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
  for (int i = 0; i < 9; ++i) R[i] = static_cast<float>(M[i]);
}

// Random occupancy: solid ellipsoid/box blobs, sparse noise, or axis-aligned
// slabs (many rays then run exactly along faces).
std::vector<uint8_t> random_grid(std::mt19937& rng, int g) {
  std::vector<uint8_t> occ(static_cast<size_t>(g) * g * g, 0);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int kind = static_cast<int>(U(rng) * 3.f);
  if (kind == 0) {
    const int blobs = 1 + static_cast<int>(U(rng) * 4);
    for (int b = 0; b < blobs; ++b) {
      float c[3], r[3];
      for (int a = 0; a < 3; ++a) { c[a] = U(rng) - 0.5f; r[a] = 0.05f + 0.4f * U(rng); }
      const bool box = U(rng) < 0.5f;
      for (int z = 0; z < g; ++z)
        for (int y = 0; y < g; ++y)
          for (int x = 0; x < g; ++x) {
            const float p[3] = {(x + 0.5f) / g - 0.5f, (y + 0.5f) / g - 0.5f, (z + 0.5f) / g - 0.5f};
            float s = 0, m = 0;
            for (int a = 0; a < 3; ++a) {
              const float q = (p[a] - c[a]) / r[a];
              s += q * q;
              m = std::max(m, std::fabs(q));
            }
            if (box ? m <= 1.f : s <= 1.f) occ[(static_cast<size_t>(z) * g + y) * g + x] = 1;
          }
    }
  } else if (kind == 1) {
    const float p = 0.002f + 0.2f * U(rng) * U(rng);
    for (auto& v : occ) v = U(rng) < p;
  } else {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<int>(U(rng) * g);
      hi[a] = std::min(g - 1, lo[a] + static_cast<int>(U(rng) * g));
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) occ[(static_cast<size_t>(z) * g + y) * g + x] = 1;
  }
  return occ;
}

// Brute force with every voxel grown (eps > 0) or shrunk (eps < 0) by eps:
// first entry t along o + t d, t >= tmin. Independent of the kernels' code.
bool brute_ray(const std::vector<uint8_t>& occ, int g, const double o[3],
               const double d[3], double tmin, double eps, double* t_hit) {
  bool any = false;
  double best = 1e300;
  const double h = 1.0 / g;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        if (!occ[(static_cast<size_t>(z) * g + y) * g + x]) continue;
        const int idx[3] = {x, y, z};
        double t0 = tmin, t1 = 1e300;
        bool ok = true;
        for (int a = 0; a < 3 && ok; ++a) {
          const double lo = idx[a] * h - 0.5 - eps, hi = (idx[a] + 1) * h - 0.5 + eps;
          if (d[a] == 0) {
            ok = o[a] >= lo && o[a] <= hi;
            continue;
          }
          double ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (ok && t0 <= t1) {
          any = true;
          best = std::min(best, t0);
        }
      }
  *t_hit = best;
  return any;
}

struct Stats {
  long pixels = 0, hits = 0, sil_ties = 0, depth_ties = 0;
};

// Checks one rendered image against the reference; rays come from ray(i, o, d).
template <class RayFn>
void compare_images(const std::vector<uint8_t>& occ, int g, int n,
                    const uint8_t* sil, const float* dep, const uint8_t* sil_ref,
                    const float* dep_ref, double tmin, double scale_eps,
                    RayFn ray, Stats* st) {
  for (int i = 0; i < n; ++i) {
    ++st->pixels;
    st->hits += sil_ref[i];
    double o[3], d[3];
    if (sil[i] != sil_ref[i]) {
      ray(i, o, d);
      double tg, ts;
      const bool grown = brute_ray(occ, g, o, d, tmin, kEps * scale_eps, &tg);
      const bool shrunk = brute_ray(occ, g, o, d, tmin, -kEps * scale_eps, &ts);
      INFO("pixel " << i << " fast " << int(sil[i]) << " ref " << int(sil_ref[i]));
      REQUIRE(grown);    // a real hit nearby
      REQUIRE(!shrunk);  // and not a clear one: a tie
      ++st->sil_ties;
      continue;
    }
    if (!sil[i]) {
      REQUIRE_FAST(dep[i] == 0.0f);
      REQUIRE_FAST(dep_ref[i] == 0.0f);
      continue;
    }
    if (std::fabs(dep[i] - dep_ref[i]) <= kDepthTol) continue;
    // A ray grazing an edge may enter a nearer voxel by a hair: the depth
    // must still lie between the grown and the shrunk brute-force depths.
    ray(i, o, d);
    double tg, ts = 1e300;
    REQUIRE(brute_ray(occ, g, o, d, tmin, kEps * scale_eps, &tg));
    brute_ray(occ, g, o, d, tmin, -kEps * scale_eps, &ts);
    INFO("pixel " << i << " depth " << dep[i] << " ref " << dep_ref[i] << " grown "
                  << tg << " shrunk " << ts);
    REQUIRE(dep[i] >= tg - kDepthTol);
    REQUIRE(dep[i] <= ts + kDepthTol);
    ++st->depth_ties;
  }
}

std::vector<Isa> isas() {
  std::vector<Isa> v;
  for (Isa i : {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon})
    if (isa_available(i)) v.push_back(i);
  return v;
}

}  // namespace

TEST_CASE("voxel_grid_build: bits, bricks and count match the dense grid", "[raycast]") {
  std::mt19937 rng(11);
  for (int it = 0; it < 200; ++it) {
    const int g = 4 * (1 + static_cast<int>(rng() % 16));
    auto occ = random_grid(rng, g);
    std::vector<float> val(occ.size());
    std::uniform_real_distribution<float> U(0.f, 1.f);
    for (size_t i = 0; i < occ.size(); ++i) val[i] = occ[i] ? 0.5f + U(rng) : 0.5f - U(rng) * 0.5f;
    static VoxelGrid a, b;
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &a) == Status::kOk);
    REQUIRE(voxel_grid_build_f32(val.data(), g, 0.5f, &b) == Status::kOk);
    REQUIRE(a.g == g);
    int count = 0;
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x) {
          const bool o = occ[(static_cast<size_t>(z) * g + y) * g + x];
          count += o;
          REQUIRE_FAST(((a.rows[z * g + y] >> x) & 1u) == o);
          REQUIRE_FAST(((a.brick_rows[(z / 4) * (g / 4) + y / 4] >> (x / 4)) & 1u) >= o);
        }
    REQUIRE(a.occupied == count);
    REQUIRE(b.occupied == count);
    REQUIRE(std::memcmp(a.rows, b.rows, sizeof(a.rows)) == 0);
    REQUIRE(std::memcmp(a.brick_rows, b.brick_rows, sizeof(a.brick_rows)) == 0);
    // The packed-bit build (voxel v = bit v % 8 of byte v / 8) is the same grid.
    std::vector<uint8_t> bits((occ.size() + 7) / 8, 0);
    for (size_t i = 0; i < occ.size(); ++i)
      if (occ[i]) bits[i / 8] = static_cast<uint8_t>(bits[i / 8] | (1u << (i % 8)));
    static VoxelGrid c;
    std::memset(&c, 0x5A, sizeof c);
    REQUIRE(voxel_grid_build_bits(bits.data(), g, &c) == Status::kOk);
    REQUIRE(c.g == g);
    REQUIRE(c.occupied == count);
    REQUIRE(std::memcmp(a.rows, c.rows, sizeof(a.rows)) == 0);
    REQUIRE(std::memcmp(a.brick_rows, c.brick_rows, sizeof(a.brick_rows)) == 0);
    // A brick bit is set only for a brick that holds a voxel.
    const int gb = g / 4;
    for (int bz = 0; bz < gb; ++bz)
      for (int by = 0; by < gb; ++by)
        for (int bx = 0; bx < gb; ++bx) {
          bool any = false;
          for (int z = 0; z < 4; ++z)
            for (int y = 0; y < 4; ++y)
              any |= ((a.rows[(bz * 4 + z) * g + by * 4 + y] >> (bx * 4)) & 0xFu) != 0;
          REQUIRE_FAST(((a.brick_rows[bz * gb + by] >> bx) & 1u) == any);
        }
  }
}

TEST_CASE("voxel_grid_build_bits: refusals", "[raycast]") {
  static VoxelGrid g;
  std::vector<uint8_t> bits(64 * 64 * 64 / 8, 0);
  CHECK(voxel_grid_build_bits(nullptr, 32, &g) == Status::kInvalidArgument);
  CHECK(voxel_grid_build_bits(bits.data(), 32, nullptr) == Status::kInvalidArgument);
  CHECK(voxel_grid_build_bits(bits.data(), 30, &g) == Status::kInvalidArgument);
  CHECK(voxel_grid_build_bits(bits.data(), 0, &g) == Status::kInvalidArgument);
  CHECK(voxel_grid_build_bits(bits.data(), 68, &g) == Status::kSizeTooLarge);
}

TEST_CASE("raycast_ortho_fitted matches the brute-force reference", "[raycast]") {
  std::mt19937 rng(1234);
  const int grids[] = {4, 8, 12, 16, 20, 24, 32, 32, 36, 48, 64};
  const int sizes[] = {1, 7, 16, 33, 64, 64, 100};
  Stats st;
  int cases = 0;
  static VoxelGrid grid;
  std::vector<uint8_t> sil, sil_ref, sil_v;
  std::vector<float> dep, dep_ref, dep_v;
  for (int it = 0; it < 1100; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    const int size = sizes[rng() % (sizeof(sizes) / sizeof(int))];
    const float margin = (rng() % 4) * 0.07f;
    auto occ = random_grid(rng, g);
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    if (it % 10 == 0) {  // axis-aligned views: rays run along voxel faces
      const float P[3][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 1, 1, 0, 0, 0, 1, 0}, {0, -1, 0, 0, 0, -1, 1, 0, 0}};
      std::memcpy(R, P[rng() % 3], sizeof(R));
    }
    const int np = size * size;
    sil.assign(np, 7); sil_ref.assign(np, 7); dep.assign(np, -7.f); dep_ref.assign(np, -7.f);
    OrthoFit fit, fit_ref;
    const Status s = raycast_ortho_fitted(grid, R, size, margin, dep.data(), sil.data(), &fit);
    const Status sr = raycast_ortho_fitted_ref(grid, R, size, margin, dep_ref.data(), sil_ref.data(), &fit_ref);
    REQUIRE(s == sr);
    if (grid.occupied == 0) {
      REQUIRE(s == Status::kEmptyMask);
      continue;
    }
    REQUIRE(s == Status::kOk);
    ++cases;
    // The fitted box is computed from the first/last voxel of each row; it
    // must equal the dense one bit for bit.
    REQUIRE(std::memcmp(&fit, &fit_ref, sizeof(fit)) == 0);
    auto ray = [&](int i, double o[3], double d[3]) {
      const int u = i % size, v = i / size;
      const float x = fit.center[0] + ((u + 0.5f) / size - 0.5f) * fit.side;
      const float y = fit.center[1] + ((v + 0.5f) / size - 0.5f) * fit.side;
      for (int a = 0; a < 3; ++a) {
        o[a] = double(x) * R[a] + double(y) * R[3 + a];
        d[a] = R[6 + a];
      }
    };
    compare_images(occ, g, np, sil.data(), dep.data(), sil_ref.data(), dep_ref.data(), -1e300, 1.0, ray, &st);
    // Silhouette-only path and every ISA variant: the same bits.
    for (Isa isa : isas()) {
      REQUIRE(isa_force(isa));
      sil_v.assign(np, 9); dep_v.assign(np, 9.f);
      REQUIRE(raycast_ortho_fitted(grid, R, size, margin, dep_v.data(), sil_v.data(), nullptr) == Status::kOk);
      REQUIRE(std::memcmp(sil_v.data(), sil.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep.data(), np * sizeof(float)) == 0);
      sil_v.assign(np, 9);
      REQUIRE(raycast_ortho_fitted(grid, R, size, margin, nullptr, sil_v.data(), nullptr) == Status::kOk);
      REQUIRE(std::memcmp(sil_v.data(), sil.data(), np) == 0);
    }
    isa_force(isas().back());
  }
  WARN("ortho: " << cases << " cases, " << st.pixels << " pixels, " << st.hits
                 << " hits, silhouette ties " << st.sil_ties << ", depth ties " << st.depth_ties);
  REQUIRE(cases >= 1000);
  REQUIRE(st.sil_ties * 1000 <= st.pixels);    // ties stay below 0.1 % of pixels
  REQUIRE(st.depth_ties * 1000 <= st.hits);
}

TEST_CASE("raycast_pinhole matches the brute-force reference", "[raycast]") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int grids[] = {4, 8, 16, 24, 32, 32, 48, 64};
  Stats st;
  int cases = 0;
  static VoxelGrid grid;
  std::vector<uint8_t> sil, sil_ref, sil_v;
  std::vector<float> dep, dep_ref, dep_v;
  for (int it = 0; it < 1000; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    const int W = 1 + static_cast<int>(rng() % 80), H = 1 + static_cast<int>(rng() % 80);
    auto occ = random_grid(rng, g);
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    const float scale = 0.3f + 1.2f * U(rng);
    float t[3] = {(U(rng) - 0.5f) * 0.6f, (U(rng) - 0.5f) * 0.6f, scale * (1.0f + 3.0f * U(rng))};
    if (it % 20 == 0) t[2] = scale * 0.2f * U(rng);  // camera inside the grid's box
    const Intrinsics K{W * (0.5f + U(rng)), H * (0.5f + U(rng)), W * (0.3f + 0.4f * U(rng)),
                       H * (0.3f + 0.4f * U(rng))};
    const int np = W * H;
    sil.assign(np, 7); sil_ref.assign(np, 7); dep.assign(np, -7.f); dep_ref.assign(np, -7.f);
    REQUIRE(raycast_pinhole(grid, R, t, scale, K, W, H, dep.data(), sil.data()) == Status::kOk);
    REQUIRE(raycast_pinhole_ref(grid, R, t, scale, K, W, H, dep_ref.data(), sil_ref.data()) == Status::kOk);
    ++cases;
    auto ray = [&](int i, double o[3], double d[3]) {
      const int u = i % W, v = i / W;
      const double a = (u + 0.5 - K.cx) / K.fx, b = (v + 0.5 - K.cy) / K.fy;
      for (int k = 0; k < 3; ++k) {
        o[k] = -(double(R[k]) * t[0] + double(R[3 + k]) * t[1] + double(R[6 + k]) * t[2]) / scale;
        d[k] = (R[k] * a + R[3 + k] * b + R[6 + k]) / scale;
      }
    };
    // Depth is in metres: the tie band scales with the object.
    compare_images(occ, g, np, sil.data(), dep.data(), sil_ref.data(), dep_ref.data(), 0.0, 1.0, ray, &st);
    for (Isa isa : isas()) {
      REQUIRE(isa_force(isa));
      sil_v.assign(np, 9); dep_v.assign(np, 9.f);
      REQUIRE(raycast_pinhole(grid, R, t, scale, K, W, H, dep_v.data(), sil_v.data()) == Status::kOk);
      REQUIRE(std::memcmp(sil_v.data(), sil.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep.data(), np * sizeof(float)) == 0);
    }
    isa_force(isas().back());
  }
  WARN("pinhole: " << cases << " cases, " << st.pixels << " pixels, " << st.hits
                   << " hits, silhouette ties " << st.sil_ties << ", depth ties " << st.depth_ties);
  REQUIRE(st.sil_ties * 1000 <= st.pixels);
  REQUIRE(st.depth_ties * 1000 <= st.hits);
}

// The dispatched paths against today's scalar walker, which they must equal
// bit for bit: every ISA, with and without depth, over random grids (odd and
// even g, all kinds), rotations (axis-aligned ones too), crop sizes with
// every tail length of an 8-ray packet, and margins; the fitted perspective
// render (its fit, projected box and render) against its scalar form.
TEST_CASE("raycast: every variant equals the scalar walker bit for bit", "[raycast]") {
  std::mt19937 rng(777);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int grids[] = {4, 8, 12, 16, 20, 24, 28, 32, 32, 32, 36, 48, 64};
  static VoxelGrid grid;
  std::vector<uint8_t> sil_s, sil_v;
  std::vector<float> dep_s, dep_v;
  long pixels = 0, hits = 0, persp = 0;
  for (int it = 0; it < 1500; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    const int size = it % 3 == 0 ? 64 : 1 + static_cast<int>(rng() % 90);
    const float margin = (rng() % 4) * 0.07f;
    auto occ = random_grid(rng, g);
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    if (it % 10 == 0) {
      const float P[3][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 1, 1, 0, 0, 0, 1, 0}, {0, -1, 0, 0, 0, -1, 1, 0, 0}};
      std::memcpy(R, P[rng() % 3], sizeof(R));
    }
    const int np = size * size;
    sil_s.assign(np, 7); dep_s.assign(np, -7.f);
    OrthoFit fit_s{}, fit_v{};
    const Status ss = raycast_ortho_fitted_scalar(grid, R, size, margin, dep_s.data(), sil_s.data(), &fit_s);
    pixels += np;
    for (int i = 0; i < np; ++i) hits += sil_s[i];
    const PinholeCrop pc{0.5f + 2.5f * U(rng), 0.f, 0.2f + 1.8f * U(rng)};
    const PinholeCrop crop{pc.d_min, pc.d_min + 0.5f * U(rng), pc.metric_width};
    std::vector<uint8_t> psil_s(np, 7), psil_v;
    std::vector<float> pdep_s(np, -7.f), pdep_v;
    OrthoFit pfit_s{}, pfit_v{};
    const Status ps = raycast_pinhole_fitted_scalar(grid, R, size, margin, crop, pdep_s.data(),
                                                    psil_s.data(), &pfit_s);
    persp += ps == Status::kOk;
    for (Isa isa : isas()) {
      INFO("isa " << isa_name(isa) << " g " << g << " size " << size << " it " << it);
      REQUIRE(isa_force(isa));
      // The same fill as the scalar run's: an error must leave the same bytes.
      sil_v.assign(np, 7); dep_v.assign(np, -7.f);
      fit_v = OrthoFit{};
      REQUIRE(raycast_ortho_fitted(grid, R, size, margin, dep_v.data(), sil_v.data(), &fit_v) == ss);
      REQUIRE(std::memcmp(&fit_v, &fit_s, sizeof(fit_v)) == 0);
      REQUIRE(std::memcmp(sil_v.data(), sil_s.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep_s.data(), np * sizeof(float)) == 0);
      sil_v.assign(np, 7);
      REQUIRE(raycast_ortho_fitted(grid, R, size, margin, nullptr, sil_v.data(), nullptr) == ss);
      REQUIRE(std::memcmp(sil_v.data(), sil_s.data(), np) == 0);
      psil_v.assign(np, 7); pdep_v.assign(np, -7.f);
      pfit_v = OrthoFit{};
      REQUIRE(raycast_pinhole_fitted(grid, R, size, margin, crop, pdep_v.data(), psil_v.data(), &pfit_v) == ps);
      REQUIRE(std::memcmp(&pfit_v, &pfit_s, sizeof(pfit_v)) == 0);
      REQUIRE(std::memcmp(psil_v.data(), psil_s.data(), np) == 0);
      REQUIRE(std::memcmp(pdep_v.data(), pdep_s.data(), np * sizeof(float)) == 0);
    }
    isa_force(isas().back());
  }
  WARN("variants: " << pixels << " pixels, " << hits << " hits, " << persp << " perspective renders");
  REQUIRE(hits * 10 > pixels);
  REQUIRE(persp > 1000);
}

// The dispatched pinhole render (the span kernel of every ISA) against the
// scalar walker, bit for bit, over random shapes (all kinds, every g), poses
// (axis-aligned ones too, where ray components are exactly 0), cameras (near
// and far, inside the grid's box, wide and narrow, off-centre) and image
// sizes with every tail length of an 8-ray packet, with and without depth.
TEST_CASE("raycast_pinhole: every variant equals the scalar walker bit for bit", "[raycast]") {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int grids[] = {4, 8, 12, 16, 20, 24, 28, 32, 32, 32, 36, 48, 64};
  static VoxelGrid grid;
  std::vector<uint8_t> sil_s, sil_v, sil_n;
  std::vector<float> dep_s, dep_v;
  long pixels = 0, hits = 0;
  for (int it = 0; it < 1500; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    const int W = 1 + static_cast<int>(rng() % 96), H = 1 + static_cast<int>(rng() % 96);
    auto occ = random_grid(rng, g);
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    if (it % 8 == 0) {
      const float P[4][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 1, 1, 0, 0, 0, 1, 0},
                             {0, -1, 0, 0, 0, -1, 1, 0, 0}, {-1, 0, 0, 0, 1, 0, 0, 0, -1}};
      std::memcpy(R, P[rng() % 4], sizeof(R));
    }
    const float scale = 0.2f + 1.5f * U(rng);
    float t[3] = {(U(rng) - 0.5f) * 0.8f, (U(rng) - 0.5f) * 0.8f, scale * (0.8f + 4.0f * U(rng))};
    if (it % 10 == 3) t[2] = scale * 0.3f * (U(rng) - 0.5f);  // camera inside the box
    if (it % 10 == 7) t[2] = -scale * U(rng);                 // object partly behind
    const float f = (it % 5 == 0 ? 0.2f : 0.6f) + 2.0f * U(rng);
    const Intrinsics K{W * f, H * f * (0.8f + 0.4f * U(rng)), W * (0.2f + 0.6f * U(rng)),
                       H * (0.2f + 0.6f * U(rng))};
    const int np = W * H;
    sil_s.assign(np, 7); dep_s.assign(np, -7.f);
    REQUIRE(raycast_pinhole_scalar(grid, R, t, scale, K, W, H, dep_s.data(), sil_s.data()) == Status::kOk);
    pixels += np;
    for (int i = 0; i < np; ++i) hits += sil_s[i];
    for (Isa isa : isas()) {
      INFO("isa " << isa_name(isa) << " g " << g << " W " << W << " H " << H << " it " << it);
      REQUIRE(isa_force(isa));
      sil_v.assign(np, 9); dep_v.assign(np, 9.f);
      REQUIRE(raycast_pinhole(grid, R, t, scale, K, W, H, dep_v.data(), sil_v.data()) == Status::kOk);
      REQUIRE(std::memcmp(sil_v.data(), sil_s.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep_s.data(), np * sizeof(float)) == 0);
      sil_n.assign(np, 9);
      REQUIRE(raycast_pinhole(grid, R, t, scale, K, W, H, nullptr, sil_n.data()) == Status::kOk);
      REQUIRE(std::memcmp(sil_n.data(), sil_s.data(), np) == 0);
    }
    isa_force(isas().back());
  }
  WARN("pinhole variants: " << pixels << " pixels, " << hits << " hits");
  REQUIRE(hits * 20 > pixels);
}

// A fitted perspective render (its fit, silhouette and depth) is the plain
// scalar render through raycast_pinhole_fitted_camera's camera, pixel for
// pixel: tracing only the pixels of the projection's box changes none.
static void require_plain_render(const VoxelGrid& grid, const float R[9], int size, float margin,
                          const PinholeCrop& crop, const OrthoFit& fit,
                          const std::vector<uint8_t>& sil, const std::vector<float>& dep) {
  float t[3];
  Intrinsics K;
  OrthoFit cfit{};
  REQUIRE(raycast_pinhole_fitted_camera(grid, R, size, margin, crop, t, &K, &cfit) == Status::kOk);
  REQUIRE(std::memcmp(&cfit, &fit, sizeof(cfit)) == 0);
  std::vector<uint8_t> plain_sil(sil.size(), 5);
  std::vector<float> plain_dep(dep.size(), -5.f);
  REQUIRE(raycast_pinhole_scalar(grid, R, t, 1.0f, K, size, size, plain_dep.data(),
                                 plain_sil.data()) == Status::kOk);
  REQUIRE(plain_sil == sil);
  REQUIRE(std::memcmp(plain_dep.data(), dep.data(), dep.size() * sizeof(float)) == 0);
}

// The fitted perspective render's every exit, fast path against the scalar
// form: status, fit and the bytes left in both buffers, also for crops whose
// numbers leave no usable camera (both then return with the orthographic
// image) and for tiny or huge depths; where the render is ok, it is the plain
// render through raycast_pinhole_fitted_camera's camera, pixel for pixel.
TEST_CASE("raycast_pinhole_fitted: every exit leaves the scalar path's bytes", "[raycast]") {
  std::mt19937 rng(31337);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int grids[] = {4, 8, 16, 24, 32, 32, 48, 64};
  static VoxelGrid grid;
  const float d_means[] = {1.0f, 1e30f, 1e36f, 1e37f, 1e38f, 3e38f};
  const float d_mins[] = {1.0f, 1e-30f, 1e-44f, 1e30f, 3e38f};
  int statuses[8] = {};
  for (int it = 0; it < 600; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    const int size = 1 + static_cast<int>(rng() % 70);
    const float margin = (rng() % 4) * 0.07f;
    auto occ = random_grid(rng, g);
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    const float dmin = it % 3 == 0 ? d_mins[rng() % 5] : 0.3f + 3.0f * U(rng);
    const float dmean = it % 3 == 1 ? d_means[rng() % 6] : dmin + U(rng);
    const PinholeCrop crop{dmin, dmean < dmin ? dmin : dmean, 0.05f + 2.0f * U(rng)};
    const int np = size * size;
    std::vector<uint8_t> sil_s(np, 7), sil_v;
    std::vector<float> dep_s(np, -7.f), dep_v;
    OrthoFit fit_s{}, fit_v{};
    const Status ss = raycast_pinhole_fitted_scalar(grid, R, size, margin, crop, dep_s.data(),
                                                    sil_s.data(), &fit_s);
    ++statuses[static_cast<int>(ss) & 7];
    if (ss == Status::kOk) {
      INFO("it " << it << " crop " << crop.d_min << " " << crop.d_mean << " " << crop.metric_width);
      require_plain_render(grid, R, size, margin, crop, fit_s, sil_s, dep_s);
    }
    for (Isa isa : isas()) {
      INFO("isa " << isa_name(isa) << " g " << g << " size " << size << " it " << it << " crop "
                  << crop.d_min << " " << crop.d_mean << " " << crop.metric_width);
      REQUIRE(isa_force(isa));
      sil_v.assign(np, 7); dep_v.assign(np, -7.f);
      fit_v = OrthoFit{};
      REQUIRE(raycast_pinhole_fitted(grid, R, size, margin, crop, dep_v.data(), sil_v.data(), &fit_v) == ss);
      REQUIRE(std::memcmp(&fit_v, &fit_s, sizeof(fit_v)) == 0);
      REQUIRE(std::memcmp(sil_v.data(), sil_s.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep_s.data(), np * sizeof(float)) == 0);
    }
    isa_force(isas().back());
  }
  WARN("fitted exits by status: ok " << statuses[static_cast<int>(Status::kOk) & 7] << ", empty "
                                     << statuses[static_cast<int>(Status::kEmptyMask) & 7]
                                     << ", invalid "
                                     << statuses[static_cast<int>(Status::kInvalidArgument) & 7]);
  REQUIRE(statuses[static_cast<int>(Status::kOk) & 7] > 0);
  REQUIRE(statuses[static_cast<int>(Status::kEmptyMask) & 7] > 0);
}

// The fast paths (the AVX2 walk stops a packet that misses the box after the
// slab test; the fitted perspective render's projected box eight corners at
// a time) against the scalar walker that traces every ray and the scalar
// box, bit for bit: shapes that stress them (single voxels,
// thin slabs and lines, sparse noise, a full grid, voxels in a grid corner),
// near-axis-aligned rotations (rays grazing faces: R perturbed by 1e-7 to
// 1e-3), crops from tiny to huge margins, and pinhole cameras close, far,
// inside the box and with the object partly outside the image or behind it.
TEST_CASE("raycast: fast paths equal the scalar walker (property test)", "[raycast]") {
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const int grids[] = {4, 8, 12, 16, 24, 32, 32, 32, 48, 64};
  static VoxelGrid grid;
  long renders = 0, fitted_ok = 0;
  double worst_gap = 0.0;  // the largest shortfall of the render's box, pixels
  for (int it = 0; it < 1500; ++it) {
    const int g = grids[rng() % (sizeof(grids) / sizeof(int))];
    std::vector<uint8_t> occ(static_cast<size_t>(g) * g * g, 0);
    auto at = [&](int x, int y, int z) -> uint8_t& {
      return occ[(static_cast<size_t>(z) * g + y) * g + x];
    };
    const int kind = it % 7;
    const int rx = static_cast<int>(rng() % g), ry = static_cast<int>(rng() % g),
              rz = static_cast<int>(rng() % g);
    if (kind == 0) {  // a single voxel, or a few far apart
      at(rx, ry, rz) = 1;
      if (U(rng) < 0.5f) at(g - 1 - rx, ry, g - 1 - rz) = 1;
    } else if (kind == 1) {  // a one-voxel-thick slab along a random axis
      const int axis = static_cast<int>(rng() % 3);
      for (int a = 0; a < g; ++a)
        for (int b = 0; b < g; ++b) {
          const int c[3] = {axis == 0 ? rx : a, axis == 1 ? ry : (axis == 0 ? a : b),
                            axis == 2 ? rz : b};
          at(c[0], c[1], c[2]) = 1;
        }
    } else if (kind == 2) {  // a one-voxel line
      for (int a = 0; a < g; ++a) at(a, ry, rz) = 1;
      if (U(rng) < 0.5f)
        for (int a = 0; a < g; ++a) at(rx, a, a) = 1;  // and a diagonal one
    } else if (kind == 3) {  // sparse noise
      const float p = 0.0005f + 0.05f * U(rng);
      for (auto& v : occ) v = U(rng) < p;
      at(rx, ry, rz) = 1;
    } else if (kind == 4) {  // full
      for (auto& v : occ) v = 1;
    } else if (kind == 5) {  // a grid corner
      at(0, 0, 0) = at(g - 1, g - 1, g - 1) = 1;
      if (U(rng) < 0.5f) at(g - 1, 0, g - 1) = 1;
    } else {  // blobs and boxes
      occ = random_grid(rng, g);
      at(rx, ry, rz) = 1;
    }
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    if (it % 3 == 0) {  // near an axis-aligned view: rays graze faces and edges
      const float P[4][9] = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 1, 1, 0, 0, 0, 1, 0},
                             {0, -1, 0, 0, 0, -1, 1, 0, 0}, {-1, 0, 0, 0, 1, 0, 0, 0, -1}};
      std::memcpy(R, P[rng() % 4], sizeof(R));
      const float eps = it % 2 ? 1e-7f : 1e-3f * U(rng);
      const float w[3] = {eps * (U(rng) - 0.5f), eps * (U(rng) - 0.5f), eps * (U(rng) - 0.5f)};
      float M[9];  // R (I + [w]x), close to a rotation
      const float W[9] = {1, -w[2], w[1], w[2], 1, -w[0], -w[1], w[0], 1};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          M[3 * i + j] = R[3 * i] * W[j] + R[3 * i + 1] * W[3 + j] + R[3 * i + 2] * W[6 + j];
      std::memcpy(R, M, sizeof(R));
    }
    const int size = it % 4 == 0 ? 64 : 1 + static_cast<int>(rng() % 128);
    const float margins[] = {0.0f, 0.07f, 0.1f, 0.5f, 3.0f, 16.0f};
    const float margin = margins[rng() % 6];
    const float dmin = it % 9 == 0 ? 0.01f + 0.05f * U(rng) : 0.3f + 4.0f * U(rng);
    const PinholeCrop crop{dmin, dmin + U(rng), 0.05f + 2.0f * U(rng)};
    const int np = size * size;
    std::vector<uint8_t> sil_s(np, 7), sil_v;
    std::vector<float> dep_s(np, -7.f), dep_v;
    OrthoFit fit_s{}, fit_v{};
    const Status ss = raycast_pinhole_fitted_scalar(grid, R, size, margin, crop, dep_s.data(),
                                                    sil_s.data(), &fit_s);
    fitted_ok += ss == Status::kOk;
    if (ss == Status::kOk) require_plain_render(grid, R, size, margin, crop, fit_s, sil_s, dep_s);
    if (ss == Status::kOk && margin <= 0.5f && size >= 16) {
      // The camera maps the voxels' exact projection onto the crop: every hit
      // pixel's centre lies inside the square of side size / (1 + 2 margin)
      // around the centre (up to float roundings), and the hits reach to
      // within a few pixels of it on the longer side.
      const double c = 0.5 * size, half = 0.5 * size / (1.0 + 2.0 * margin);
      int x0 = size, x1 = -1, y0 = size, y1 = -1;
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x)
          if (sil_s[static_cast<size_t>(y) * size + x]) {
            x0 = std::min(x0, x); x1 = std::max(x1, x);
            y0 = std::min(y0, y); y1 = std::max(y1, y);
          }
      INFO("it " << it << " g " << g << " size " << size << " margin " << margin);
      const double eps = 1e-3 * size;
      REQUIRE(x0 + 0.5 >= c - half - eps);
      REQUIRE(x1 + 0.5 <= c + half + eps);
      REQUIRE(y0 + 0.5 >= c - half - eps);
      REQUIRE(y1 + 0.5 <= c + half + eps);
      // (Solid shapes with voxels of a pixel or more: a lone voxel smaller
      // than a pixel may fall between the pixel centres.)
      if ((kind == 4 || kind == 6) && size >= g)
        worst_gap = std::max(worst_gap, 2.0 * half - std::max(x1 - x0 + 1, y1 - y0 + 1));
    }
    // A pinhole camera: near (the object partly outside the image, or partly
    // behind the camera), far, or inside the box.
    const int W = 1 + static_cast<int>(rng() % 80), H = 1 + static_cast<int>(rng() % 80);
    const float scale = 0.3f + U(rng);
    float t[3] = {(U(rng) - 0.5f) * scale, (U(rng) - 0.5f) * scale, scale * (0.6f + 3.0f * U(rng))};
    if (it % 5 == 1) t[2] = scale * (0.55f + 0.1f * U(rng));      // near: crosses the image edges
    if (it % 5 == 2) t[2] = scale * 0.2f * (U(rng) - 0.5f);       // inside / partly behind
    const float f = 0.3f + 2.0f * U(rng);
    const Intrinsics K{W * f, H * f, W * (0.1f + 0.8f * U(rng)), H * (0.1f + 0.8f * U(rng))};
    std::vector<uint8_t> psil_s(static_cast<size_t>(W) * H, 7), psil_v;
    std::vector<float> pdep_s(static_cast<size_t>(W) * H, -7.f), pdep_v;
    REQUIRE(raycast_pinhole_scalar(grid, R, t, scale, K, W, H, pdep_s.data(), psil_s.data()) ==
            Status::kOk);
    std::vector<uint8_t> osil_s(np, 7), osil_v;
    std::vector<float> odep_s(np, -7.f), odep_v;
    OrthoFit ofit_s{}, ofit_v{};
    const Status os = raycast_ortho_fitted_scalar(grid, R, size, margin, odep_s.data(),
                                                  osil_s.data(), &ofit_s);
    for (Isa isa : isas()) {
      INFO("isa " << isa_name(isa) << " it " << it << " kind " << kind << " g " << g << " size "
                  << size << " margin " << margin);
      REQUIRE(isa_force(isa));
      sil_v.assign(np, 7); dep_v.assign(np, -7.f);
      fit_v = OrthoFit{};
      REQUIRE(raycast_pinhole_fitted(grid, R, size, margin, crop, dep_v.data(), sil_v.data(),
                                     &fit_v) == ss);
      REQUIRE(std::memcmp(&fit_v, &fit_s, sizeof(fit_v)) == 0);
      REQUIRE(std::memcmp(sil_v.data(), sil_s.data(), np) == 0);
      REQUIRE(std::memcmp(dep_v.data(), dep_s.data(), np * sizeof(float)) == 0);
      psil_v.assign(psil_s.size(), 9); pdep_v.assign(pdep_s.size(), 9.f);
      REQUIRE(raycast_pinhole(grid, R, t, scale, K, W, H, pdep_v.data(), psil_v.data()) ==
              Status::kOk);
      REQUIRE(psil_v == psil_s);
      REQUIRE(std::memcmp(pdep_v.data(), pdep_s.data(), pdep_s.size() * sizeof(float)) == 0);
      osil_v.assign(np, 7); odep_v.assign(np, -7.f);
      ofit_v = OrthoFit{};
      REQUIRE(raycast_ortho_fitted(grid, R, size, margin, odep_v.data(), osil_v.data(), &ofit_v) ==
              os);
      REQUIRE(std::memcmp(&ofit_v, &ofit_s, sizeof(ofit_v)) == 0);
      REQUIRE(osil_v == osil_s);
      REQUIRE(std::memcmp(odep_v.data(), odep_s.data(), np * sizeof(float)) == 0);
    }
    isa_force(isas().back());
    ++renders;
  }
  WARN("fast paths: " << renders << " shapes, " << fitted_ok
                       << " fitted perspective renders ok; their hits' box at most " << worst_gap
                       << " px short of the fitted square");
  REQUIRE(fitted_ok > 700);
  REQUIRE(worst_gap < 3.0);
}

TEST_CASE("raycast: error codes", "[raycast]") {
  static VoxelGrid grid;
  std::vector<uint8_t> occ(32 * 32 * 32, 0);
  std::vector<float> val(32 * 32 * 32, 0.f);
  REQUIRE(voxel_grid_build_u8(nullptr, 32, &grid) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_u8(occ.data(), 32, nullptr) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_u8(occ.data(), 0, &grid) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_u8(occ.data(), 6, &grid) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_u8(occ.data(), -4, &grid) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_u8(occ.data(), 68, &grid) == Status::kSizeTooLarge);
  REQUIRE(voxel_grid_build_f32(val.data(), 32, NAN, &grid) == Status::kInvalidArgument);
  REQUIRE(voxel_grid_build_f32(nullptr, 32, 0.5f, &grid) == Status::kInvalidArgument);

  const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  uint8_t sil[256 * 256];
  float dep[256 * 256];
  OrthoFit fit;
  REQUIRE(voxel_grid_build_u8(occ.data(), 32, &grid) == Status::kOk);
  REQUIRE(raycast_ortho_fitted(grid, I, 64, 0.1f, dep, sil, &fit) == Status::kEmptyMask);
  REQUIRE(raycast_ortho_fitted_ref(grid, I, 64, 0.1f, dep, sil, &fit) == Status::kEmptyMask);
  occ[(16 * 32 + 16) * 32 + 16] = 1;
  REQUIRE(voxel_grid_build_u8(occ.data(), 32, &grid) == Status::kOk);
  REQUIRE(raycast_ortho_fitted(grid, I, 64, 0.1f, dep, sil, &fit) == Status::kOk);
  // One voxel seen face-on fills the crop's inner 1/(1+2 margin).
  REQUIRE(fit.side == Approx(1.2f / 32));
  REQUIRE(raycast_ortho_fitted(grid, nullptr, 64, 0.1f, dep, sil, &fit) == Status::kInvalidArgument);
  REQUIRE(raycast_ortho_fitted(grid, I, 64, 0.1f, dep, nullptr, &fit) == Status::kInvalidArgument);
  REQUIRE(raycast_ortho_fitted(grid, I, 0, 0.1f, dep, sil, &fit) == Status::kInvalidArgument);
  REQUIRE(raycast_ortho_fitted(grid, I, 257, 0.1f, dep, sil, &fit) == Status::kSizeTooLarge);
  REQUIRE(raycast_ortho_fitted(grid, I, 64, -0.1f, dep, sil, &fit) == Status::kInvalidArgument);
  REQUIRE(raycast_ortho_fitted(grid, I, 64, NAN, dep, sil, &fit) == Status::kInvalidArgument);
  const float Rn[9] = {1, 0, 0, 0, NAN, 0, 0, 0, 1};
  REQUIRE(raycast_ortho_fitted(grid, Rn, 64, 0.1f, dep, sil, &fit) == Status::kInvalidArgument);
  VoxelGrid* bad = &grid;
  bad->g = 7;
  REQUIRE(raycast_ortho_fitted(*bad, I, 64, 0.1f, dep, sil, &fit) == Status::kInvalidArgument);
  bad->g = 32;

  const float t[3] = {0, 0, 2};
  const Intrinsics K{100, 100, 32, 32};
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, K, 64, 64, dep, sil) == Status::kOk);
  REQUIRE(raycast_pinhole(grid, I, nullptr, 1.f, K, 64, 64, dep, sil) == Status::kInvalidArgument);
  REQUIRE(raycast_pinhole(grid, I, t, 0.f, K, 64, 64, dep, sil) == Status::kInvalidArgument);
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, Intrinsics{0, 100, 32, 32}, 64, 64, dep, sil) == Status::kInvalidArgument);
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, K, 0, 64, dep, sil) == Status::kInvalidArgument);
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, K, 1025, 1, dep, sil) == Status::kSizeTooLarge);
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, K, 64, 64, dep, nullptr) == Status::kInvalidArgument);
  // An empty grid renders an empty image (no error: nothing is in view).
  occ[(16 * 32 + 16) * 32 + 16] = 0;
  REQUIRE(voxel_grid_build_u8(occ.data(), 32, &grid) == Status::kOk);
  sil[0] = 5;
  dep[0] = 5.f;
  REQUIRE(raycast_pinhole(grid, I, t, 1.f, K, 64, 64, dep, sil) == Status::kOk);
  REQUIRE(sil[0] == 0);
  REQUIRE(dep[0] == 0.f);
}

namespace {

uint64_t fnv1a(uint64_t h, const void* p, size_t n) {
  const uint8_t* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

// Rotations from integer-seeded quaternions, float ops only (no libm but
// IEEE sqrt), so the inputs themselves have the same bits on every build.
void golden_rotation(uint32_t k, float R[9]) {
  float q[4];
  uint32_t s = 0x9E3779B9u * (k + 1);
  for (float& v : q) {
    s ^= s << 13; s ^= s >> 17; s ^= s << 5;
    v = static_cast<float>(static_cast<int32_t>(s >> 8) - (1 << 23)) / 8388608.0f;
  }
  const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const float w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  const float M[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
  std::memcpy(R, M, sizeof(M));
}

}  // namespace

// Same inputs, same bits on every build (x86-64 at any -O, aarch64 under
// qemu): a hash of fitted-ortho and pinhole renders of a fixed solid.
TEST_CASE("raycast: golden bits", "[raycast]") {
  const int g = 32;
  std::vector<uint8_t> occ(g * g * g, 0);
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        // Integer ellipsoid plus a box: exact on every build.
        const int dx = 2 * x - 31, dy = 2 * y - 31, dz = 2 * z - 31;
        const bool ell = dx * dx * 4 + dy * dy * 9 + dz * dz * 16 <= 4 * 900;
        const bool box = x >= 20 && x < 30 && y >= 4 && y < 12 && z >= 10 && z < 22;
        occ[(z * g + y) * g + x] = ell || box;
      }
  static VoxelGrid grid;
  REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
  uint64_t h = 1469598103934665603ull;
  static uint8_t sil[64 * 64];
  static float dep[64 * 64];
  for (uint32_t k = 0; k < 16; ++k) {
    float R[9];
    golden_rotation(k, R);
    OrthoFit fit;
    REQUIRE(raycast_ortho_fitted(grid, R, 64, 0.1f, dep, sil, &fit) == Status::kOk);
    h = fnv1a(h, sil, sizeof(sil));
    h = fnv1a(h, dep, sizeof(dep));
    h = fnv1a(h, &fit, sizeof(fit));
    const float t[3] = {0.05f, -0.1f, 1.7f};
    REQUIRE(raycast_pinhole(grid, R, t, 0.8f, Intrinsics{60.f, 58.f, 31.5f, 29.f}, 64, 60, dep,
                            sil) == Status::kOk);
    h = fnv1a(h, sil, 64 * 60);
    h = fnv1a(h, dep, 64 * 60 * sizeof(float));
  }
  WARN("raycast golden hash " << h);
  REQUIRE(h == 3657390219837004038ull);
}

// A perspective view of a shape, cut into a crop by the input adapter, is
// matched by raycast_pinhole_fitted far better than by the orthographic fit
// when the camera is close (strong perspective), and as well when it is far.
TEST_CASE("raycast_pinhole_fitted reproduces the adapter's crop of a pinhole view", "[raycast]") {
  const int g = 32, W = 640, H = 480, C = 64;
  const float margin = 0.1f;
  std::mt19937 rng(4242);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  std::vector<float> depth(size_t(W) * H), cdepth(size_t(C) * C), rdepth(size_t(C) * C);
  std::vector<uint8_t> mask(size_t(W) * H), cmask(size_t(C) * C), sil(size_t(C) * C);
  double iou_near_p = 0, iou_near_o = 0, iou_far_p = 0, iou_far_o = 0;
  int n_near = 0, n_far = 0;
  for (int it = 0; it < 60; ++it) {
    // An asymmetric solid: a box with a block on one end (a car-like body).
    std::vector<uint8_t> occ(size_t(g) * g * g, 0);
    const float hx = 0.3f + 0.2f * U(rng), hy = 0.1f + 0.15f * U(rng), hz = 0.15f + 0.2f * U(rng);
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x) {
          const float p[3] = {(x + 0.5f) / g - 0.5f, (y + 0.5f) / g - 0.5f, (z + 0.5f) / g - 0.5f};
          const bool body = std::fabs(p[0]) < hx && std::fabs(p[1]) < hy && std::fabs(p[2]) < hz;
          const bool top = p[0] > 0.0f && p[0] < hx && p[1] < -hy + 0.01f && p[1] > -hy - 0.15f &&
                           std::fabs(p[2]) < hz;
          occ[size_t((z * g + y) * g + x)] = body || top;
        }
    auto grid = std::make_unique<VoxelGrid>();
    REQUIRE(voxel_grid_build_u8(occ.data(), g, grid.get()) == Status::kOk);
    float R[9];
    random_rotation(rng, R);
    const bool near = it % 2 == 0;
    const float scale = 1.0f;                            // metres per object unit
    const float z = near ? 1.6f + 0.6f * U(rng) : 25.0f;  // metres
    const float t[3] = {0.0f, 0.0f, z};
    const float f = near ? 525.0f : 525.0f * 25.0f / 1.9f;  // similar image size
    const Intrinsics K{f, f, 0.5f * W, 0.5f * H};
    REQUIRE(raycast_pinhole(*grid, R, t, scale, K, W, H, depth.data(), mask.data()) == Status::kOk);
    DepthImage img;
    img.width = W;
    img.height = H;
    img.depth_m = depth.data();
    img.mask = mask.data();
    AdapterParams ap;
    ap.crop = C;
    ap.margin = margin;
    AdapterInfo info;
    if (adapt_view(img, Camera{f, f, 0.5f * W, 0.5f * H, 0}, ap, cdepth.data(), cmask.data(), &info) !=
        Status::kOk)
      continue;
    // The crop's virtual camera: R_crop = ray_R^T R (ray_R is close to I here).
    float Rc[9];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        float s = 0;
        for (int k = 0; k < 3; ++k) s += info.ray_R[k * 3 + i] * R[k * 3 + j];
        Rc[i * 3 + j] = s;
      }
    auto iou = [&](const std::vector<uint8_t>& a) {
      int I = 0, Un = 0;
      for (int p = 0; p < C * C; ++p) {
        I += a[p] && cmask[p];
        Un += a[p] || cmask[p];
      }
      return Un ? double(I) / Un : 0.0;
    };
    OrthoFit fit{};
    const PinholeCrop pc{info.d_min, info.d_mean, info.metric_width};
    REQUIRE(raycast_pinhole_fitted(*grid, Rc, C, margin, pc, rdepth.data(), sil.data(), &fit) == Status::kOk);
    CHECK(fit.side > 0.0f);
    const double ip = iou(sil);
    REQUIRE(raycast_ortho_fitted(*grid, Rc, C, margin, nullptr, sil.data(), nullptr) == Status::kOk);
    const double io = iou(sil);
    (near ? iou_near_p : iou_far_p) += ip;
    (near ? iou_near_o : iou_far_o) += io;
    ++(near ? n_near : n_far);
  }
  REQUIRE(n_near > 20);
  REQUIRE(n_far > 20);
  iou_near_p /= n_near, iou_near_o /= n_near, iou_far_p /= n_far, iou_far_o /= n_far;
  INFO("mean IoU with the adapter crop: near perspective " << iou_near_p << ", near ortho " << iou_near_o
                                                           << ", far perspective " << iou_far_p
                                                           << ", far ortho " << iou_far_o);
  CHECK(iou_near_p > 0.93);
  CHECK(iou_near_p > iou_near_o + 0.02);
  CHECK(iou_far_p > 0.93);
  CHECK(std::fabs(iou_far_p - iou_far_o) < 0.02);
  // Bad arguments.
  auto grid = std::make_unique<VoxelGrid>();
  std::vector<uint8_t> one(size_t(g) * g * g, 1);
  REQUIRE(voxel_grid_build_u8(one.data(), g, grid.get()) == Status::kOk);
  const float I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  OrthoFit fit{};
  CHECK(raycast_pinhole_fitted(*grid, I3, C, margin, PinholeCrop{0.0f, 1.0f, 1.0f}, rdepth.data(), sil.data(), &fit) ==
        Status::kInvalidArgument);
  CHECK(raycast_pinhole_fitted(*grid, I3, C, margin, PinholeCrop{1.0f, NAN, 1.0f}, rdepth.data(), sil.data(), &fit) ==
        Status::kInvalidArgument);
  CHECK(raycast_pinhole_fitted(*grid, I3, C, margin, PinholeCrop{1.0f, 1.0f, 1.0f}, nullptr, sil.data(), &fit) ==
        Status::kInvalidArgument);
  CHECK(raycast_pinhole_fitted(*grid, I3, C, margin, PinholeCrop{1.0f, 1.0f, 1.0f}, rdepth.data(), sil.data(), nullptr) ==
        Status::kInvalidArgument);
  auto empty = std::make_unique<VoxelGrid>();
  std::vector<uint8_t> none(size_t(g) * g * g, 0);
  REQUIRE(voxel_grid_build_u8(none.data(), g, empty.get()) == Status::kOk);
  CHECK(raycast_pinhole_fitted(*empty, I3, C, margin, PinholeCrop{1.0f, 1.2f, 1.0f}, rdepth.data(), sil.data(), &fit) ==
        Status::kEmptyMask);
}
