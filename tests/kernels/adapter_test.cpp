// Input adapter: every error code, the documented rule replayed independently
// over random images, uint16-mm vs float-metre inputs, translation/scale
// invariance, and the rule shared with raycast_ortho_fitted.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/raycast.h"

using namespace hbeo;
using namespace hbeo::kernels;

// Per-pixel checks: Catch's bookkeeping only on failure (keeps qemu runs short).
#define REQUIRE_FAST(...) \
  do {                    \
    if (!(__VA_ARGS__)) REQUIRE(__VA_ARGS__); \
  } while (0)

namespace {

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

// A car-like solid: body box plus a cabin box, G = 32.
const VoxelGrid& car_grid() {
  static VoxelGrid grid;
  static bool built = false;
  if (!built) {
    const int g = 32;
    std::vector<uint8_t> occ(g * g * g, 0);
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x) {
          const float px = (x + 0.5f) / g - 0.5f, py = (y + 0.5f) / g - 0.5f,
                      pz = (z + 0.5f) / g - 0.5f;
          const bool body = py >= -0.2f && py <= 0.02f && std::fabs(pz) <= 0.22f;
          const bool cabin = px >= -0.3f && px <= 0.15f && py > 0.02f && py <= 0.2f &&
                             std::fabs(pz) <= 0.19f;
          occ[(z * g + y) * g + x] = body || cabin;
        }
    REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
    built = true;
  }
  return grid;
}

struct View {
  int w = 0, h = 0;
  std::vector<float> depth;
  std::vector<uint8_t> mask;
  DepthImage image() const {
    DepthImage img;
    img.width = w;
    img.height = h;
    img.depth_m = depth.data();
    img.mask = mask.data();
    return img;
  }
};

View render_pinhole(const float R[9], const float t[3], float scale, const Intrinsics& K,
                    int w, int h) {
  View v;
  v.w = w;
  v.h = h;
  v.depth.assign(static_cast<size_t>(w) * h, 0.f);
  v.mask.assign(static_cast<size_t>(w) * h, 0);
  REQUIRE(raycast_pinhole(car_grid(), R, t, scale, K, w, h, v.depth.data(), v.mask.data()) ==
          Status::kOk);
  return v;
}

double mask_diff_fraction(const uint8_t* a, const uint8_t* b, int n) {
  int diff = 0;
  for (int i = 0; i < n; ++i) diff += (a[i] != 0) != (b[i] != 0);
  return double(diff) / n;
}

}  // namespace

TEST_CASE("adapt_view: error codes", "[adapter]") {
  const int W = 16, H = 12;
  std::vector<float> dm(W * H, 1.0f);
  std::vector<uint16_t> dmm(W * H, 1000);
  std::vector<uint8_t> mask(W * H, 0);
  for (int y = 3; y < 8; ++y)
    for (int x = 4; x < 10; ++x) mask[y * W + x] = 1;
  DepthImage img;
  img.width = W;
  img.height = H;
  img.depth_m = dm.data();
  img.mask = mask.data();
  const Camera cam{500.f, 500.f, 8.f, 6.f, 0};
  AdapterParams p;
  static float crop[kAdapterMaxCrop * kAdapterMaxCrop];
  static uint8_t cm[kAdapterMaxCrop * kAdapterMaxCrop];
  AdapterInfo info;
  REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kOk);
  REQUIRE(adapt_view(img, cam, p, nullptr, cm, &info) == Status::kInvalidArgument);
  REQUIRE(adapt_view(img, cam, p, crop, nullptr, &info) == Status::kInvalidArgument);
  REQUIRE(adapt_view(img, cam, p, crop, cm, nullptr) == Status::kInvalidArgument);
  {
    DepthImage b = img;
    b.mask = nullptr;
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kInvalidArgument);
    b = img;
    b.depth_m = nullptr;  // no depth at all
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kInvalidArgument);
    b = img;
    b.depth_mm = dmm.data();  // both depths
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kInvalidArgument);
    b = img;
    b.width = 0;
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kInvalidArgument);
    b.width = -3;
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kInvalidArgument);
    b = img;
    b.width = kAdapterMaxWidth + 1;  // checked before any pixel is read
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kSizeTooLarge);
    b = img;
    b.height = kAdapterMaxHeight + 1;
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kSizeTooLarge);
  }
  {
    AdapterParams q = p;
    q.crop = kAdapterMaxCrop + 1;
    REQUIRE(adapt_view(img, cam, q, crop, cm, &info) == Status::kSizeTooLarge);
    q.crop = 0;
    REQUIRE(adapt_view(img, cam, q, crop, cm, &info) == Status::kInvalidArgument);
    q = p;
    q.margin = NAN;
    REQUIRE(adapt_view(img, cam, q, crop, cm, &info) == Status::kInvalidArgument);
    q.margin = -0.5f;
    REQUIRE(adapt_view(img, cam, q, crop, cm, &info) == Status::kInvalidArgument);
    q = p;
    q.min_bbox = 0;
    REQUIRE(adapt_view(img, cam, q, crop, cm, &info) == Status::kInvalidArgument);
    Camera c = cam;
    c.fx = 0.f;
    REQUIRE(adapt_view(img, c, p, crop, cm, &info) == Status::kInvalidArgument);
    c = cam;
    c.orthographic = 2;
    REQUIRE(adapt_view(img, c, p, crop, cm, &info) == Status::kInvalidArgument);
  }
  // Bad depth inside the mask; the same values outside the mask are ignored.
  for (float bad : {NAN, INFINITY, -INFINITY, 0.0f, -1.0f}) {
    dm[5 * W + 6] = bad;
    REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kBadDepth);
    dm[5 * W + 6] = 1.0f;
    dm[0] = bad;
    REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kOk);
    dm[0] = 1.0f;
  }
  {
    DepthImage b = img;
    b.depth_m = nullptr;
    b.depth_mm = dmm.data();
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kOk);
    dmm[5 * W + 6] = 0;
    REQUIRE(adapt_view(b, cam, p, crop, cm, &info) == Status::kBadDepth);
    dmm[5 * W + 6] = 1000;
  }
  std::vector<uint8_t> m2(W * H, 0);
  img.mask = m2.data();
  REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kEmptyMask);
  m2[4 * W + 4] = 1;  // one pixel
  REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kMaskTooSmall);
  m2[4 * W + 5] = 1;  // 2 x 1: still below min_bbox = 2 in height
  REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kMaskTooSmall);
  m2[5 * W + 5] = 1;  // 2 x 2
  REQUIRE(adapt_view(img, cam, p, crop, cm, &info) == Status::kOk);
  REQUIRE(info.mask_pixels == 3);
  REQUIRE(info.bbox[0] == 4);
  REQUIRE(info.bbox[1] == 4);
  REQUIRE(info.bbox[2] == 5);
  REQUIRE(info.bbox[3] == 5);
}

TEST_CASE("adapt_view follows the documented rule on random images", "[adapter]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  static float crop[kAdapterMaxCrop * kAdapterMaxCrop], crop2[kAdapterMaxCrop * kAdapterMaxCrop];
  static uint8_t cm[kAdapterMaxCrop * kAdapterMaxCrop], cm2[kAdapterMaxCrop * kAdapterMaxCrop];
  int checked = 0;
  for (int it = 0; it < 1000; ++it) {
    const int W = 2 + static_cast<int>(rng() % 120), H = 2 + static_cast<int>(rng() % 100);
    std::vector<uint8_t> mask(W * H, 0);
    std::vector<uint16_t> mm(W * H, 0);
    std::vector<float> m(W * H, 0.f);
    // A random rectangle or ellipse of the object, sometimes touching the border.
    const float cx = U(rng) * W, cy = U(rng) * H, rx = 1 + U(rng) * W * 0.6f,
                ry = 1 + U(rng) * H * 0.6f;
    const bool rect = U(rng) < 0.5f;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float qx = (x + 0.5f - cx) / rx, qy = (y + 0.5f - cy) / ry;
        const bool in = rect ? (std::fabs(qx) <= 1 && std::fabs(qy) <= 1) : (qx * qx + qy * qy <= 1);
        mm[y * W + x] = static_cast<uint16_t>(300 + rng() % 5000);
        m[y * W + x] = static_cast<float>(mm[y * W + x]) * 0.001f;
        mask[y * W + x] = in ? static_cast<uint8_t>(1 + rng() % 255) : 0;
      }
    AdapterParams p;
    p.crop = 1 + static_cast<int>(rng() % kAdapterMaxCrop);
    p.margin = U(rng) * 0.4f;
    p.background = -1.0f - U(rng);
    p.min_bbox = 1 + static_cast<int>(rng() % 3);
    Camera cam{100.f + 900.f * U(rng), 100.f + 900.f * U(rng), W * U(rng), H * U(rng),
               static_cast<int>(rng() % 2)};
    DepthImage img;
    img.width = W;
    img.height = H;
    img.mask = mask.data();
    img.depth_m = m.data();
    AdapterInfo info, info2;
    const Status s = adapt_view(img, cam, p, crop, cm, &info);

    // Replay of adapter.h's rule.
    int x0 = W, y0 = H, x1 = -1, y1 = -1, n = 0;
    float dmin = 1e30f;
    double dsum = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (mask[y * W + x]) {
          x0 = std::min(x0, x); x1 = std::max(x1, x);
          y0 = std::min(y0, y); y1 = std::max(y1, y);
          dmin = std::min(dmin, m[y * W + x]);
          dsum += m[y * W + x];
          ++n;
        }
    if (n == 0) {
      REQUIRE(s == Status::kEmptyMask);
      continue;
    }
    if (x1 - x0 + 1 < p.min_bbox || y1 - y0 + 1 < p.min_bbox) {
      REQUIRE(s == Status::kMaskTooSmall);
      continue;
    }
    REQUIRE(s == Status::kOk);
    ++checked;
    const float S = static_cast<float>(std::max(x1 - x0 + 1, y1 - y0 + 1)) * (1.0f + 2.0f * p.margin);
    const float ccx = (x0 + x1 + 1) * 0.5f, ccy = (y0 + y1 + 1) * 0.5f;
    const float dmean = static_cast<float>(dsum / n);
    const float Wm = cam.orthographic ? S / cam.fx : S / cam.fx * dmean;
    REQUIRE(info.bbox[0] == x0);
    REQUIRE(info.bbox[1] == y0);
    REQUIRE(info.bbox[2] == x1);
    REQUIRE(info.bbox[3] == y1);
    REQUIRE(info.mask_pixels == n);
    REQUIRE(info.side_px == S);
    REQUIRE(info.center_px[0] == ccx);
    REQUIRE(info.center_px[1] == ccy);
    REQUIRE(info.d_min == dmin);
    REQUIRE(info.d_mean == Approx(dmean).epsilon(1e-6));
    REQUIRE(info.metric_width == Approx(Wm).epsilon(1e-6));
    int masked = 0;
    for (int v = 0; v < p.crop; ++v)
      for (int u = 0; u < p.crop; ++u) {
        const float sx = ccx + ((u + 0.5f) / p.crop - 0.5f) * S;
        const float sy = ccy + ((v + 0.5f) / p.crop - 0.5f) * S;
        const int px = static_cast<int>(std::floor(sx)), py = static_cast<int>(std::floor(sy));
        const bool in = px >= 0 && py >= 0 && px < W && py < H && mask[py * W + px];
        const int o = v * p.crop + u;
        REQUIRE_FAST(cm[o] == (in ? 1 : 0));
        masked += in;
        if (in)
          REQUIRE_FAST(crop[o] == Approx((m[py * W + px] - dmin) / Wm).epsilon(1e-5).margin(1e-6));
        else
          REQUIRE_FAST(crop[o] == p.background);
      }
    // The crop covers the whole box, so some object pixel is always sampled
    // when the crop is at least as fine as the box.
    if (p.crop >= std::max(x1 - x0 + 1, y1 - y0 + 1)) REQUIRE(masked > 0);
    // ray_R: a rotation taking +Z to the crop-centre ray (identity for ortho).
    const float* Q = info.ray_R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double dot = 0;
        for (int k = 0; k < 3; ++k) dot += double(Q[3 * k + i]) * Q[3 * k + j];
        REQUIRE(dot == Approx(i == j ? 1.0 : 0.0).margin(2e-6));
      }
    double ray[3] = {1e-300, 0, 1};
    if (!cam.orthographic) {
      ray[0] = (ccx - cam.cx) / cam.fx;
      ray[1] = (ccy - cam.cy) / cam.fy;
    } else {
      ray[0] = 0;
    }
    const double rn = std::sqrt(ray[0] * ray[0] + ray[1] * ray[1] + 1);
    for (int k = 0; k < 3; ++k) REQUIRE(Q[3 * k + 2] == Approx(ray[k] / rn).margin(2e-6));
    // Minimal rotation: its axis is perpendicular to Z (no twist about the ray).
    REQUIRE(Q[1] == Approx(Q[3]).margin(1e-6));
    // uint16 millimetres give the very same bits as the same depths in metres.
    DepthImage img2 = img;
    img2.depth_m = nullptr;
    img2.depth_mm = mm.data();
    REQUIRE(adapt_view(img2, cam, p, crop2, cm2, &info2) == Status::kOk);
    REQUIRE(std::memcmp(crop, crop2, sizeof(float) * p.crop * p.crop) == 0);
    REQUIRE(std::memcmp(cm, cm2, p.crop * p.crop) == 0);
    REQUIRE(std::memcmp(&info, &info2, sizeof(info)) == 0);
  }
  REQUIRE(checked > 800);
}

TEST_CASE("adapt_view removes translation and scale", "[adapter]") {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const Intrinsics K{4000.f, 4000.f, 320.f, 240.f};
  const Camera cam{K.fx, K.fy, K.cx, K.cy, 0};
  AdapterParams p;
  static float c1[64 * 64], c2[64 * 64];
  static uint8_t m1[64 * 64], m2[64 * 64];
  double worst = 0, worst_depth = 0;
  for (int it = 0; it < 20; ++it) {
    float R[9];
    random_rotation(rng, R);
    // The same object at 20 m and at 30 m, 1.5x bigger, off-centre.
    const float t1[3] = {0.f, 0.f, 20.f};
    const float t2[3] = {(U(rng) - 0.5f) * 0.8f, (U(rng) - 0.5f) * 0.6f, 30.f};
    const View a = render_pinhole(R, t1, 1.0f, K, 640, 480);
    const View b = render_pinhole(R, t2, 1.5f, K, 640, 480);
    AdapterInfo ia, ib;
    REQUIRE(adapt_view(a.image(), cam, p, c1, m1, &ia) == Status::kOk);
    REQUIRE(adapt_view(b.image(), cam, p, c2, m2, &ib) == Status::kOk);
    const double f = mask_diff_fraction(m1, m2, 64 * 64);
    worst = std::max(worst, f);
    REQUIRE(f <= 0.02);
    double sum = 0;
    int n = 0;
    for (int i = 0; i < 64 * 64; ++i)
      if (m1[i] && m2[i]) {
        sum += std::fabs(c1[i] - c2[i]);
        ++n;
      }
    REQUIRE(n > 0);
    worst_depth = std::max(worst_depth, sum / n);
    // Normalised depth (crop widths): the 1-2 degree change of viewpoint and
    // the perspective of a 1 m object at 20-30 m leave about 1 %.
    REQUIRE(sum / n <= 0.025);
    // The crop-centre ray points at the object.
    const double tn = std::sqrt(double(t2[0]) * t2[0] + double(t2[1]) * t2[1] + double(t2[2]) * t2[2]);
    double cosang = 0;
    for (int k = 0; k < 3; ++k) cosang += ib.ray_R[3 * k + 2] * t2[k] / tn;
    REQUIRE(cosang > std::cos(0.3 * M_PI / 180));
  }
  WARN("translation/scale: worst mask difference " << worst * 100 << " % of crop pixels, worst mean depth difference " << worst_depth);
}

TEST_CASE("adapt_view of an orthographic-like render equals raycast_ortho_fitted", "[adapter]") {
  std::mt19937 rng(33);
  AdapterParams p;
  static float ca[64 * 64], cr[64 * 64];
  static uint8_t ma[64 * 64], mr[64 * 64];
  double worst_pin = 0, worst_ortho = 0, sum_pin = 0, sum_ortho = 0;
  const int kCases = 12;
  for (int it = 0; it < kCases; ++it) {
    float R[9];
    random_rotation(rng, R);
    OrthoFit fit;
    REQUIRE(raycast_ortho_fitted(car_grid(), R, 64, p.margin, cr, mr, &fit) == Status::kOk);
    // (1) A pinhole camera 1000 m away with a long lens: nearly orthographic.
    const float t[3] = {0.f, 0.f, 1000.f};
    const Intrinsics K{4.0e5f, 4.0e5f, 500.f, 500.f};
    const View a = render_pinhole(R, t, 1.0f, K, 1000, 1000);
    AdapterInfo info;
    REQUIRE(adapt_view(a.image(), Camera{K.fx, K.fy, K.cx, K.cy, 0}, p, ca, ma, &info) == Status::kOk);
    const double fp = mask_diff_fraction(ma, mr, 64 * 64);
    // (2) Our own 256 x 256 orthographic render, depth shifted to be positive.
    static float dh[256 * 256];
    static uint8_t sh[256 * 256];
    OrthoFit fh;
    REQUIRE(raycast_ortho_fitted(car_grid(), R, 256, 0.3f, dh, sh, &fh) == Status::kOk);
    for (float& d : dh) d += 2.0f;
    DepthImage img;
    img.width = img.height = 256;
    img.depth_m = dh;
    img.mask = sh;
    REQUIRE(adapt_view(img, Camera{256.f / fh.side, 256.f / fh.side, 0.f, 0.f, 1}, p, ca, ma, &info) ==
            Status::kOk);
    const double fo = mask_diff_fraction(ma, mr, 64 * 64);
    // Normalised depths agree: (z - z_min) / side on both sides.
    float zmin = 1e30f;
    for (int i = 0; i < 64 * 64; ++i)
      if (mr[i]) zmin = std::min(zmin, cr[i]);
    double dsum = 0;
    int n = 0;
    for (int i = 0; i < 64 * 64; ++i)
      if (ma[i] && mr[i]) {
        dsum += std::fabs(ca[i] - (cr[i] - zmin) / fit.side);
        ++n;
      }
    REQUIRE(n > 0);
    REQUIRE(dsum / n <= 0.01);
    worst_pin = std::max(worst_pin, fp);
    worst_ortho = std::max(worst_ortho, fo);
    sum_pin += fp;
    sum_ortho += fo;
    REQUIRE(fp <= 0.02);
    REQUIRE(fo <= 0.02);
  }
  WARN("shared rule: mask difference vs raycast_ortho_fitted, pinhole 1000 m: mean "
       << 100 * sum_pin / kCases << " % worst " << 100 * worst_pin << " %; ortho 256: mean "
       << 100 * sum_ortho / kCases << " % worst " << 100 * worst_ortho << " %");
}

// Same inputs, same bits on every build: a hash of adapted crops of fixed
// pinhole renders (float-metre and uint16-millimetre inputs).
TEST_CASE("adapt_view: golden bits", "[adapter]") {
  uint64_t h = 1469598103934665603ull;
  auto fnv = [&](const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  static float crop[64 * 64];
  static uint8_t cm[64 * 64];
  const Intrinsics K{525.f, 525.f, 319.5f, 239.5f};
  for (int k = 0; k < 6; ++k) {
    // Rotation about a fixed axis by exact float ops (a quaternion with
    // rational parts, normalised with IEEE sqrt).
    const float q[4] = {1.0f, 0.25f * k, 0.5f - 0.125f * k, 0.1f * k};
    const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const float w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    const float R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    const float t[3] = {0.1f * k - 0.2f, 0.05f, 1.5f + 0.25f * k};
    View v = render_pinhole(R, t, 0.45f, K, 640, 480);
    AdapterInfo info;
    REQUIRE(adapt_view(v.image(), Camera{K.fx, K.fy, K.cx, K.cy, 0}, AdapterParams{}, crop, cm,
                       &info) == Status::kOk);
    fnv(crop, sizeof(crop));
    fnv(cm, sizeof(cm));
    fnv(&info, sizeof(info));
    std::vector<uint16_t> mm(v.depth.size());
    for (size_t i = 0; i < mm.size(); ++i) mm[i] = static_cast<uint16_t>(v.depth[i] * 1000.0f + 0.5f);
    DepthImage img = v.image();
    img.depth_m = nullptr;
    img.depth_mm = mm.data();
    REQUIRE(adapt_view(img, Camera{K.fx, K.fy, K.cx, K.cy, 0}, AdapterParams{}, crop, cm, &info) ==
            Status::kOk);
    fnv(crop, sizeof(crop));
    fnv(&info, sizeof(info));
  }
  WARN("adapter golden hash " << h);
  REQUIRE(h == 15484834202430758252ull);
}

TEST_CASE("mirror_columns_f32 reverses every row, twice is the identity", "[adapter]") {
  std::mt19937 gen(11);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  for (int w : {1, 2, 7, 64}) {
    for (int h : {1, 3, 64}) {
      std::vector<float> img(std::size_t(w) * h), orig;
      for (float& v : img) v = u(gen);
      orig = img;
      mirror_columns_f32(img.data(), w, h);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          REQUIRE(img[std::size_t(y) * w + x] == orig[std::size_t(y) * w + (w - 1 - x)]);
      mirror_columns_f32(img.data(), w, h);
      REQUIRE(std::memcmp(img.data(), orig.data(), sizeof(float) * img.size()) == 0);
    }
  }
}

// Found by tests/fuzz/adapter_fuzz: a principal point far outside the image
// (or a tiny focal length) overflowed the ray's float square, and ray_R came
// out as no rotation; a focal length or depth at the edge of float gave a
// metric width of 0 or Inf and a NaN crop with kOk.
TEST_CASE("adapt_view: cameras and depths at the edge of float", "[adapter]") {
  const int W = 16, H = 12;
  std::vector<float> dm(W * H, 1.5f);
  std::vector<uint8_t> mask(W * H, 0);
  for (int y = 3; y < 8; ++y)
    for (int x = 4; x < 10; ++x) mask[y * W + x] = 1;
  DepthImage img;
  img.width = W;
  img.height = H;
  img.depth_m = dm.data();
  img.mask = mask.data();
  AdapterParams p;
  static float crop[kAdapterMaxCrop * kAdapterMaxCrop];
  static uint8_t cm[kAdapterMaxCrop * kAdapterMaxCrop];
  AdapterInfo info;

  auto rotation_ok = [](const float R[9]) {
    for (int i = 0; i < 9; ++i)
      if (!std::isfinite(R[i])) return false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += double(R[3 * i + k]) * R[3 * j + k];
        if (std::fabs(d - (i == j)) > 1e-5) return false;
      }
    const double det = double(R[0]) * (double(R[4]) * R[8] - double(R[5]) * R[7]) -
                       double(R[1]) * (double(R[3]) * R[8] - double(R[5]) * R[6]) +
                       double(R[2]) * (double(R[3]) * R[7] - double(R[4]) * R[6]);
    return std::fabs(det - 1.0) < 1e-5;
  };

  SECTION("principal point far outside: ray_R stays a rotation") {
    for (float f : {1e-3f, 1.0f, 500.0f})
      for (float c : {1e3f, 1e10f, 1.8e19f, 2e19f, 1e30f, 3e38f, -3e38f}) {
        CAPTURE(f, c);
        const Camera cams[] = {{f, f, c, 6.f, 0}, {f, f, 8.f, c, 0}, {f, f, c, -c, 0}};
        for (const Camera& cam : cams) {
          const Status s = adapt_view(img, cam, p, crop, cm, &info);
          if (s != Status::kOk) {
            REQUIRE(s == Status::kInvalidArgument);  // metric width out of float
            continue;
          }
          REQUIRE(rotation_ok(info.ray_R));
        }
      }
    // Continuity across the float/double switch: nearly the same ray.
    REQUIRE(adapt_view(img, Camera{1.0f, 1.0f, 1.8e19f, 6.f, 0}, p, crop, cm, &info) == Status::kOk);
    float a[9];
    std::memcpy(a, info.ray_R, sizeof a);
    REQUIRE(adapt_view(img, Camera{1.0f, 1.0f, 2.0e19f, 6.f, 0}, p, crop, cm, &info) == Status::kOk);
    for (int i = 0; i < 9; ++i) REQUIRE(std::fabs(a[i] - info.ray_R[i]) < 1e-6f);
    REQUIRE(info.ray_R[2] == -1.0f);  // R e_z = the ray, along -x
  }
  SECTION("metric width or normalised depth outside float: kInvalidArgument") {
    REQUIRE(adapt_view(img, Camera{2e-38f, 2e-38f, 8.f, 6.f, 0}, p, crop, cm, &info) ==
            Status::kInvalidArgument);
    REQUIRE(adapt_view(img, Camera{1e-38f, 1e-38f, 0.f, 0.f, 1}, p, crop, cm, &info) ==
            Status::kInvalidArgument);
    std::vector<float> tiny(W * H, 1e-44f);
    img.depth_m = tiny.data();
    REQUIRE(adapt_view(img, Camera{3e38f, 3e38f, 8.f, 6.f, 0}, p, crop, cm, &info) ==
            Status::kInvalidArgument);
    // Depths 1 .. 3e38 m under fx = 1e38: a finite metric width (0.72 m),
    // but the farthest depth overflows once normalised.
    std::vector<float> wide(W * H, 1.0f);
    wide[5 * W + 6] = 3e38f;
    img.depth_m = wide.data();
    REQUIRE(adapt_view(img, Camera{1e38f, 1e38f, 8.f, 6.f, 0}, p, crop, cm, &info) ==
            Status::kInvalidArgument);
    // The same image with a sane far depth and camera is fine.
    wide[5 * W + 6] = 3.0f;
    REQUIRE(adapt_view(img, Camera{500.f, 500.f, 8.f, 6.f, 0}, p, crop, cm, &info) == Status::kOk);
  }
}

// ---------------------------------------------------------------------------
// rectify_view

namespace {

// Pose in the ray frame of a crop (adapter.h): R_ray = ray_R^T R.
void to_ray_frame(const float ray_R[9], const float R[9], float out[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float s = 0.f;
      for (int k = 0; k < 3; ++k) s += ray_R[3 * k + i] * R[3 * k + j];
      out[3 * i + j] = s;
    }
}

struct CropCompare {
  double mask_diff = 0, depth_diff = 0;
};

// A crop against raycast_ortho_fitted's render of the same object seen along
// the ray: mask disagreement and mean normalised-depth difference.
CropCompare compare_with_ortho(const float* c, const uint8_t* m, const float R_ray[9], float margin) {
  static float cr[64 * 64];
  static uint8_t mr[64 * 64];
  OrthoFit fit;
  REQUIRE(raycast_ortho_fitted(car_grid(), R_ray, 64, margin, cr, mr, &fit) == Status::kOk);
  float zmin = 1e30f;
  for (int i = 0; i < 64 * 64; ++i)
    if (mr[i]) zmin = std::min(zmin, cr[i]);
  CropCompare r;
  r.mask_diff = mask_diff_fraction(m, mr, 64 * 64);
  int n = 0;
  for (int i = 0; i < 64 * 64; ++i)
    if (m[i] && mr[i]) {
      r.depth_diff += std::fabs(c[i] - (cr[i] - zmin) / fit.side);
      ++n;
    }
  REQUIRE(n > 0);
  r.depth_diff /= n;
  return r;
}

}  // namespace

TEST_CASE("rectify_view: error codes", "[adapter][rectify]") {
  const Intrinsics K{525.f, 525.f, 319.5f, 239.5f};
  const Camera cam{K.fx, K.fy, K.cx, K.cy, 0};
  float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const float t[3] = {0.f, 0.f, 2.f};
  View v = render_pinhole(R, t, 0.5f, K, 640, 480);
  static float crop[64 * 64];
  static uint8_t cm[64 * 64];
  AdapterParams p;
  AdapterInfo info;
  RectifyInfo ri;
  REQUIRE(adapt_view(v.image(), cam, p, crop, cm, &info) == Status::kOk);
  REQUIRE(rectify_view(v.image(), cam, p, info, crop, cm, &ri) == Status::kOk);
  REQUIRE(rectify_view(v.image(), cam, p, info, nullptr, cm, &ri) == Status::kInvalidArgument);
  REQUIRE(rectify_view(v.image(), cam, p, info, crop, nullptr, &ri) == Status::kInvalidArgument);
  REQUIRE(rectify_view(v.image(), cam, p, info, crop, cm, nullptr) == Status::kInvalidArgument);
  Camera c = cam;
  c.orthographic = 1;  // pinhole views only
  REQUIRE(rectify_view(v.image(), c, p, info, crop, cm, &ri) == Status::kInvalidArgument);
  c = cam;
  c.fy = NAN;
  REQUIRE(rectify_view(v.image(), c, p, info, crop, cm, &ri) == Status::kInvalidArgument);
  for (float s : {0.5f, 4.5f, NAN}) {
    AdapterParams q = p;
    q.splat = s;
    REQUIRE(rectify_view(v.image(), cam, q, info, crop, cm, &ri) == Status::kInvalidArgument);
    q = p;
    q.density = s == 4.5f ? 65.0f : s;
    REQUIRE(rectify_view(v.image(), cam, q, info, crop, cm, &ri) == Status::kInvalidArgument);
  }
  {
    AdapterParams q = p;
    q.crop = kAdapterMaxCrop + 1;
    REQUIRE(rectify_view(v.image(), cam, q, info, crop, cm, &ri) == Status::kSizeTooLarge);
  }
  AdapterInfo bad = info;
  bad.bbox[2] = 640;  // outside the image
  REQUIRE(rectify_view(v.image(), cam, p, bad, crop, cm, &ri) == Status::kInvalidArgument);
  bad = info;
  bad.ray_R[4] = INFINITY;
  REQUIRE(rectify_view(v.image(), cam, p, bad, crop, cm, &ri) == Status::kInvalidArgument);
  bad = info;
  bad.side_px = 0.0f;
  REQUIRE(rectify_view(v.image(), cam, p, bad, crop, cm, &ri) == Status::kInvalidArgument);
  // An object pixel with bad depth, and a box with no object pixel.
  View w = v;
  const int i = (info.bbox[1] + info.bbox[3]) / 2 * 640 + (info.bbox[0] + info.bbox[2]) / 2;
  REQUIRE(w.mask[i]);
  w.depth[i] = NAN;
  REQUIRE(rectify_view(w.image(), cam, p, info, crop, cm, &ri) == Status::kBadDepth);
  std::fill(w.mask.begin(), w.mask.end(), 0);
  REQUIRE(rectify_view(w.image(), cam, p, info, crop, cm, &ri) == Status::kEmptyMask);
}

// The point of it: a pinhole view of a near object, rectified, is the crop an
// orthographic camera looking along the crop centre's ray gives, off-centre
// or not, where the adapter's own crop is keystoned.
TEST_CASE("rectify_view of a near pinhole view is the orthographic crop along its ray",
          "[adapter][rectify]") {
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  const Intrinsics K{525.f, 525.f, 319.5f, 239.5f};
  const Camera cam{K.fx, K.fy, K.cx, K.cy, 0};
  AdapterParams p;
  static float cp[64 * 64], cq[64 * 64];
  static uint8_t mp[64 * 64], mq[64 * 64];
  double sum_rect = 0, sum_plain = 0, sum_rect_d = 0, sum_plain_d = 0, worst = 0;
  int cases = 0, gaps = 0, max_stride = 0;
  for (int it = 0; it < 24; ++it) {
    float R[9];
    random_rotation(rng, R);
    // A 1 m object 1.2 .. 4 m away (130 .. 440 pixels: several pixels per
    // crop pixel) or a 0.3 m one 3 .. 6 m away (26 .. 53 pixels: a pixel per
    // crop pixel or less), off the axis by up to 20 degrees.
    const bool small = it % 3 == 2;
    const float scale = small ? 0.3f : 1.0f;
    const float z = small ? 3.f + 3.f * U(rng) : 1.2f + 2.8f * U(rng);
    const float t[3] = {(U(rng) - 0.5f) * 0.6f * z, (U(rng) - 0.5f) * 0.45f * z, z};
    const View v = render_pinhole(R, t, scale, K, 640, 480);
    AdapterInfo info;
    RectifyInfo ri;
    REQUIRE(adapt_view(v.image(), cam, p, cp, mp, &info) == Status::kOk);
    REQUIRE(rectify_view(v.image(), cam, p, info, cq, mq, &ri) == Status::kOk);
    REQUIRE(ri.crop_pixels > 0);
    REQUIRE(ri.metric_width > 0.f);
    float R_ray[9];
    to_ray_frame(info.ray_R, R, R_ray);
    const CropCompare plain = compare_with_ortho(cp, mp, R_ray, p.margin);
    const CropCompare rect = compare_with_ortho(cq, mq, R_ray, p.margin);
    INFO("case " << it << " at " << z << " m: rectified " << rect.mask_diff << " / " << rect.depth_diff
                  << ", adapter's crop " << plain.mask_diff << " / " << plain.depth_diff);
    // What is left is what the pinhole cannot see (the orthographic
    // outline's far side on a near object) and, for the small ones, one
    // source pixel per crop pixel.
    REQUIRE(rect.mask_diff <= 0.05);
    REQUIRE(rect.depth_diff <= 0.04);
    sum_rect += rect.mask_diff;
    sum_plain += plain.mask_diff;
    sum_rect_d += rect.depth_diff;
    sum_plain_d += plain.depth_diff;
    worst = std::max(worst, rect.mask_diff);
    gaps += ri.gaps_filled;
    max_stride = std::max(max_stride, ri.stride);
    REQUIRE(ri.stride >= 1);
    ++cases;
  }
  REQUIRE(max_stride >= 3);  // the near views are sampled
  // On average nearer the orthographic crop than the keystoned one, in depth
  // by far.
  REQUIRE(sum_rect < 0.8 * sum_plain);
  REQUIRE(sum_rect_d < 0.3 * sum_plain_d);
  WARN("rectify: mask difference vs orthographic along the ray, mean " << 100 * sum_rect / cases
       << " % (worst " << 100 * worst << " %), adapter's crop " << 100 * sum_plain / cases
       << " %; depth " << sum_rect_d / cases << " vs " << sum_plain_d / cases
       << " crop widths; gaps filled " << gaps << "; largest stride " << max_stride);
}

// Millimetre and metre inputs give the same bits, as adapt_view's do.
TEST_CASE("rectify_view: uint16 millimetres and float metres agree bit for bit",
          "[adapter][rectify]") {
  const Intrinsics K{525.f, 525.f, 319.5f, 239.5f};
  const Camera cam{K.fx, K.fy, K.cx, K.cy, 0};
  std::mt19937 rng(5);
  static float c1[64 * 64], c2[64 * 64];
  static uint8_t m1[64 * 64], m2[64 * 64];
  for (int it = 0; it < 4; ++it) {
    float R[9];
    random_rotation(rng, R);
    const float t[3] = {0.3f * it - 0.4f, 0.1f, 1.5f + 0.5f * it};
    View v = render_pinhole(R, t, 0.6f, K, 640, 480);
    std::vector<uint16_t> mm(v.depth.size());
    for (size_t i = 0; i < mm.size(); ++i) {
      mm[i] = static_cast<uint16_t>(v.depth[i] * 1000.0f + 0.5f);
      v.depth[i] = static_cast<float>(mm[i]) * 0.001f;
    }
    DepthImage a = v.image(), b = v.image();
    b.depth_m = nullptr;
    b.depth_mm = mm.data();
    AdapterInfo ia, ib;
    RectifyInfo ra, rb;
    REQUIRE(adapt_view(a, cam, AdapterParams{}, c1, m1, &ia) == Status::kOk);
    REQUIRE(rectify_view(a, cam, AdapterParams{}, ia, c1, m1, &ra) == Status::kOk);
    REQUIRE(adapt_view(b, cam, AdapterParams{}, c2, m2, &ib) == Status::kOk);
    REQUIRE(rectify_view(b, cam, AdapterParams{}, ib, c2, m2, &rb) == Status::kOk);
    REQUIRE(std::memcmp(c1, c2, sizeof(c1)) == 0);
    REQUIRE(std::memcmp(m1, m2, sizeof(m1)) == 0);
    REQUIRE(std::memcmp(&ra, &rb, sizeof(ra)) == 0);
  }
}
