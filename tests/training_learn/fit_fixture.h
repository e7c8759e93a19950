// The tiny training set of the trainer's tests: two classes of procedural
// voxel shapes (a car-like body, a chair), rendered orthographically in the
// test with a z-buffer, and the small network and subspace they train.
#pragma once
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "fit.h"

namespace hbeo::learn::fit_fixture {

constexpr int kGrid = 16, kCrop = 32;

struct Box {
  double lo[3], hi[3];
};

// Class 0: a car-like body with a cabin towards the back; class 1: a chair
// with a seat, a back at -x and four legs. Both asymmetric front to back.
inline std::vector<Box> make_shape(int cls, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  auto j = [&](double s) { return s * u(*rng); };
  if (cls == 0) {
    const double w = 0.22 + j(0.04), h = 0.12 + j(0.03);
    return {{{-0.5, -0.25, -w}, {0.5, -0.25 + 2 * h, w}},
            {{-0.35 + j(0.05), -0.25 + 2 * h, -w * 0.8}, {0.05 + j(0.05), 0.1 + h + j(0.03), w * 0.8}}};
  }
  const double s = 0.32 + j(0.05), sy = -0.05 + j(0.05);
  std::vector<Box> b = {{{-s, sy, -s}, {s, sy + 0.1, s}},
                        {{-s, sy + 0.1, -s}, {-s + 0.12, 0.5, s}}};
  for (double lx : {-1.0, 1.0})
    for (double lz : {-1.0, 1.0})
      b.push_back({{lx * s - 0.06, -0.5, lz * s - 0.06}, {lx * s + 0.06, sy, lz * s + 0.06}});
  for (auto& x : b)
    for (int k = 0; k < 3; ++k) x.lo[k] = std::max(x.lo[k], -0.5), x.hi[k] = std::min(x.hi[k], 0.5);
  return b;
}

inline void mat_mul(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) C[i * 3 + k] = A[i * 3] * B[k] + A[i * 3 + 1] * B[3 + k] + A[i * 3 + 2] * B[6 + k];
}

// Rodrigues log map with the branch near pi.
inline void rotation_to_axis_angle(const double R[9], float r[3]) {
  const double c = std::max(-1.0, std::min(1.0, (R[0] + R[4] + R[8] - 1) / 2));
  const double th = std::acos(c);
  double v[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
  if (th < 1e-6) {
    for (int i = 0; i < 3; ++i) r[i] = float(v[i] / 2);
  } else if (th < M_PI - 1e-3) {
    for (int i = 0; i < 3; ++i) r[i] = float(v[i] * th / (2 * std::sin(th)));
  } else {
    // R + I = 2 k k^T near pi: take the largest column.
    int i = R[0] >= R[4] && R[0] >= R[8] ? 0 : (R[4] >= R[8] ? 1 : 2);
    double k[3];
    for (int a = 0; a < 3; ++a) k[a] = R[a * 3 + i] + (a == i ? 1 : 0);
    const double n = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    const double sg = (k[0] * v[0] + k[1] * v[1] + k[2] * v[2]) < 0 ? -1 : 1;
    for (int a = 0; a < 3; ++a) r[a] = float(sg * k[a] / n * th);
  }
}

inline data::Dataset make_dataset(int train_per_class, int val_per_class, int views_train, int views_val) {
  data::Dataset ds;
  ds.crop = kCrop;
  ds.grid = kGrid;
  ds.classes = {"car", "chair"};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> roll(0, 25.0 / 2.5758 * M_PI / 180);
  for (int cls = 0; cls < 2; ++cls)
    for (int i = 0; i < train_per_class + val_per_class; ++i) {
      data::Object o;
      o.class_id = uint32_t(cls);
      o.split = i < train_per_class ? data::Split::kTrain : data::Split::kVal;
      o.voxels.assign(kGrid * kGrid * kGrid / 8, 0);
      const auto boxes = make_shape(cls, &rng);
      for (int z = 0; z < kGrid; ++z)
        for (int y = 0; y < kGrid; ++y)
          for (int x = 0; x < kGrid; ++x) {
            const double p[3] = {(x + 0.5) / kGrid - 0.5, (y + 0.5) / kGrid - 0.5, (z + 0.5) / kGrid - 0.5};
            for (const auto& b : boxes)
              if (p[0] >= b.lo[0] && p[0] <= b.hi[0] && p[1] >= b.lo[1] && p[1] <= b.hi[1] &&
                  p[2] >= b.lo[2] && p[2] <= b.hi[2]) {
                const int v = x + kGrid * (y + kGrid * z);
                o.voxels[v >> 3] |= uint8_t(1 << (v & 7));
                break;
              }
          }
      ds.objects.push_back(o);
    }
  for (uint32_t oi = 0; oi < ds.objects.size(); ++oi) {
    const auto& o = ds.objects[oi];
    const int nv = o.split == data::Split::kTrain ? views_train : views_val;
    for (int k = 0; k < nv; ++k) {
      // Azimuth and elevation over the full range, roll ~ N(0, sigma).
      const double az = 2 * M_PI * u01(rng), el = std::asin(2 * u01(rng) - 1), rl = roll(rng);
      const double Ry[9] = {std::cos(az), 0, std::sin(az), 0, 1, 0, -std::sin(az), 0, std::cos(az)};
      const double Rx[9] = {1, 0, 0, 0, std::cos(el), -std::sin(el), 0, std::sin(el), std::cos(el)};
      const double Rz[9] = {std::cos(rl), -std::sin(rl), 0, std::sin(rl), std::cos(rl), 0, 0, 0, 1};
      double T[9], R[9];
      mat_mul(Rx, Ry, T);
      mat_mul(Rz, T, R);
      data::View v;
      v.object = oi;
      rotation_to_axis_angle(R, v.axis_angle);
      // Orthographic voxel splatting with a z-buffer, depth scaled to [0, 1].
      std::vector<float> zb(kCrop * kCrop, 1e9f);
      const double win = 1.8;
      for (int z = 0; z < kGrid; ++z)
        for (int y = 0; y < kGrid; ++y)
          for (int x = 0; x < kGrid; ++x) {
            if (!o.voxel(kGrid, x, y, z)) continue;
            const double p[3] = {(x + 0.5) / kGrid - 0.5, (y + 0.5) / kGrid - 0.5, (z + 0.5) / kGrid - 0.5};
            const double cx = R[0] * p[0] + R[1] * p[1] + R[2] * p[2];
            const double cy = R[3] * p[0] + R[4] * p[1] + R[5] * p[2];
            const double cz = R[6] * p[0] + R[7] * p[1] + R[8] * p[2];
            const int px = int(std::floor((cx / win + 0.5) * kCrop - 0.5));
            const int py = int(std::floor((-cy / win + 0.5) * kCrop - 0.5));
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx) {
                const int qx = px + dx, qy = py + dy;
                if (qx < 0 || qy < 0 || qx >= kCrop || qy >= kCrop) continue;
                zb[qy * kCrop + qx] = std::min(zb[qy * kCrop + qx], float(cz));
              }
          }
      v.depth.resize(kCrop * kCrop);
      for (int i = 0; i < kCrop * kCrop; ++i) {
        if (zb[i] > 1e8f) {
          v.depth[i] = 0;
          continue;
        }
        const double xv = (zb[i] + 1.0) / 2.0;  // adapter-style value in [0, 1]
        v.depth[i] = uint16_t(std::max(1.0, std::min(65535.0, std::nearbyint((xv + 1) * 16384))));
      }
      ds.views.push_back(std::move(v));
    }
  }
  return ds;
}

inline Subspace make_subspace(const data::Dataset& ds) {
  SubspaceOptions so;
  so.dim = 8;
  so.verbose = false;
  return build_subspace(ds, so, nullptr);
}

inline FitOptions small_options() {
  FitOptions o;
  o.channels = {8, 16, 16, 32, 32};
  o.fc = 64;
  o.batch = 32;
  o.threads = 1;
  o.seed = 5;
  o.verbose = false;
  return o;
}

inline std::string tmpdir(const std::string& tag) {
  const std::string d = "/tmp/hbeo_fit_test_" + std::to_string(getpid()) + "_" + tag;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace hbeo::learn::fit_fixture
