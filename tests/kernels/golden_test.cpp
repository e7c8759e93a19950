// Golden test of the kernels: fixed inputs through every kernel, outputs
// hashed. The committed hashes (tests/data/kernels_golden.txt) must come out
// of every build: -O0 and -O2, each HBEO_ISA variant, and aarch64 under qemu.
// Regenerate after an intended change with
//   HBEO_GOLDEN_PRINT=1 build/native/tests/test_kernels_golden
// and commit the printed lines.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/detmath.h"
#include "hbeo/kernels/gmm.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/rng.h"
#include "hbeo/kernels/sdf.h"
#include "hbeo/kernels/so3.h"

namespace k = hbeo::kernels;

namespace {

// FNV-1a 64 over raw bytes.
struct Hash {
  uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T> void add(const T& v) { bytes(&v, sizeof v); }
  template <class T> void add(const std::vector<T>& v) { bytes(v.data(), v.size() * sizeof(T)); }
};

// Integer-only generator, so inputs cannot differ between builds.
struct Lcg {
  uint64_t s;
  explicit Lcg(uint64_t seed) : s(seed) {}
  uint32_t next() { s = s * 6364136223846793005ull + 1442695040888963407ull; return uint32_t(s >> 33); }
  float uniform(float lo, float hi) { return lo + (hi - lo) * float(next() & 0xFFFFFF) * (1.0f / 16777216.0f); }
};

std::map<std::string, std::string> load_expected() {
  std::map<std::string, std::string> m;
  std::ifstream f(std::string(HBEO_TEST_DATA_DIR) + "/kernels_golden.txt");
  std::string name, value;
  while (f >> name >> value) m[name] = value;
  return m;
}

void check(const char* name, const Hash& h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h.h));
  if (std::getenv("HBEO_GOLDEN_PRINT")) std::printf("%s %s\n", name, buf);
  static const auto expected = load_expected();
  const auto it = expected.find(name);
  INFO("kernel " << name << " hash " << buf << " (isa " << k::isa_name(k::isa_active()) << ")");
  REQUIRE(it != expected.end());
  CHECK(it->second == buf);
}

// A solid blob with a hole: an ellipsoid minus a box, on a g^3 grid.
std::vector<uint8_t> blob(int g) {
  std::vector<uint8_t> occ(std::size_t(g) * g * g);
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const float px = (x + 0.5f) / g - 0.5f, py = (y + 0.5f) / g - 0.5f, pz = (z + 0.5f) / g - 0.5f;
        const bool in = px * px / 0.2f + py * py / 0.05f + pz * pz / 0.1f < 1.0f;
        const bool hole = px > 0.1f && py > 0.0f;
        occ[(std::size_t(z) * g + y) * g + x] = in && !hole;
      }
  return occ;
}

void rotation(Lcg& rng, float R[9]) {
  const float r[3] = {rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)};
  k::so3_exp(r, R);
}

}  // namespace

TEST_CASE("golden: detmath", "[golden]") {
  Hash h;
  Lcg rng(1);
  for (int i = 0; i < 20000; ++i) {
    const float x = rng.uniform(-80, 80), u = rng.uniform(-1, 1), p = rng.uniform(1e-6f, 1e6f);
    h.add(k::exp_f32(x));
    h.add(k::log_f32(p));
    h.add(k::log1p_f32(rng.uniform(-0.9f, 10.0f)));
    h.add(k::sin_f32(x));
    h.add(k::cos_f32(x));
    h.add(k::acos_f32(u));
    h.add(k::atan2_f32(u, rng.uniform(-1, 1)));
    h.add(k::sqrt_f32(p));
  }
  check("detmath", h);
}

TEST_CASE("golden: rng, so3, gmm", "[golden]") {
  Hash h;
  for (uint64_t i = 0; i < 2000; ++i) {
    h.add(k::rng_bits(42, 3, i));
    float n[2], q[4];
    k::rng_normal2(42, 1, i, n);
    k::rng_uniform_quat(42, 2, i, q);
    h.add(n);
    h.add(q);
    float R[9], r[3];
    k::quat_to_matrix(q, R);
    k::so3_log(R, r);
    h.add(R);
    h.add(r);
  }
  Lcg rng(2);
  k::Gmm3 g{};  // zeroed: unused components must not hash garbage
  float logits[5], means[15], var_pre[15];
  for (float& v : logits) v = rng.uniform(-3, 3);
  for (float& v : means) v = rng.uniform(-3, 3);
  for (float& v : var_pre) v = rng.uniform(-6, 2);
  k::gmm3_from_logits(5, logits, means, var_pre, 1e-4f, &g);
  h.add(g);
  for (uint64_t i = 0; i < 2000; ++i) {
    float x[3], A[9], B[9];
    k::gmm3_sample(g, 7, 0, i, x);
    h.add(x);
    h.add(k::gmm3_log_density(g, x));
    rotation(rng, A);
    rotation(rng, B);
    h.add(k::so3_geodesic_deg(A, B));
  }
  check("rng_so3_gmm", h);
}

TEST_CASE("golden: sdf", "[golden]") {
  Hash h;
  Lcg rng(3);
  static uint8_t scratch[1 << 20];
  for (int size : {7, 33, 64, 128}) {
    std::vector<uint8_t> mask(std::size_t(size) * size);
    for (int t = 0; t < 4; ++t) {
      const float cx = rng.uniform(0.3f, 0.7f) * size, cy = rng.uniform(0.3f, 0.7f) * size;
      const float rx = rng.uniform(0.1f, 0.3f) * size, ry = rng.uniform(0.1f, 0.3f) * size;
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
          const float dx = (x - cx) / rx, dy = (y - cy) / ry;
          mask[std::size_t(y) * size + x] = (dx * dx + dy * dy < 1.0f) || (rng.next() % 97 == 0);
        }
      std::vector<float> sdf(mask.size());
      REQUIRE(k::sdf_f32_u8(mask.data(), size, size, sdf.data(), scratch, sizeof scratch) == hbeo::Status::kOk);
      h.add(sdf);
      std::vector<float> other(sdf.size());
      for (std::size_t i = 0; i < other.size(); ++i) other[i] = sdf[(i * 7) % sdf.size()];
      h.add(k::sdf_error_frobenius(sdf.data(), other.data(), int(sdf.size())));
    }
  }
  check("sdf", h);
}

TEST_CASE("golden: raycast", "[golden]") {
  Hash h;
  Lcg rng(4);
  static k::VoxelGrid grid;
  for (int g : {16, 32}) {
    const auto occ = blob(g);
    REQUIRE(k::voxel_grid_build_u8(occ.data(), g, &grid) == hbeo::Status::kOk);
    for (int t = 0; t < 8; ++t) {
      float R[9];
      rotation(rng, R);
      std::vector<float> depth(64 * 64);
      std::vector<uint8_t> sil(64 * 64);
      k::OrthoFit fit{};
      REQUIRE(k::raycast_ortho_fitted(grid, R, 64, 0.1f, depth.data(), sil.data(), &fit) == hbeo::Status::kOk);
      h.add(depth);
      h.add(sil);
      h.add(fit);
      const float tr[3] = {rng.uniform(-0.1f, 0.1f), rng.uniform(-0.1f, 0.1f), rng.uniform(1.5f, 3.0f)};
      const k::Intrinsics K{525.0f, 525.0f, 80.0f, 60.0f};
      std::vector<float> pd(160 * 120);
      std::vector<uint8_t> ps(160 * 120);
      REQUIRE(k::raycast_pinhole(grid, R, tr, 0.5f, K, 160, 120, pd.data(), ps.data()) == hbeo::Status::kOk);
      h.add(pd);
      h.add(ps);
    }
  }
  check("raycast", h);
}

TEST_CASE("golden: adapter", "[golden]") {
  Hash h;
  const int w = 320, hgt = 240;
  std::vector<float> depth(std::size_t(w) * hgt, 0.0f);
  std::vector<uint8_t> mask(depth.size(), 0);
  for (int y = 0; y < hgt; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = (x - 170.0f) / 60.0f, dy = (y - 110.0f) / 40.0f;
      if (dx * dx + dy * dy < 1.0f) {
        mask[std::size_t(y) * w + x] = 1;
        depth[std::size_t(y) * w + x] = 1.5f + 0.1f * dx * dx + 0.05f * dy;
      }
    }
  k::DepthImage img;
  img.width = w;
  img.height = hgt;
  img.depth_m = depth.data();
  img.mask = mask.data();
  const k::Camera cam{262.5f, 262.5f, 160.0f, 120.0f, 0};
  k::AdapterParams params;
  std::vector<float> crop(64 * 64);
  std::vector<uint8_t> cmask(64 * 64);
  k::AdapterInfo info;
  std::memset(&info, 0, sizeof info);
  REQUIRE(k::adapt_view(img, cam, params, crop.data(), cmask.data(), &info) == hbeo::Status::kOk);
  h.add(crop);
  h.add(cmask);
  h.add(info);
  check("adapter", h);
}

TEST_CASE("golden: network kernels and decode", "[golden]") {
  Hash h;
  Lcg rng(5);
  // The default network's first layers at full size, then the fc layers.
  std::vector<float> x(64 * 64), w1(3 * 3 * 16), b1(16), y1(64 * 64 * 16);
  for (float& v : x) v = rng.uniform(-1, 1);
  for (float& v : w1) v = rng.uniform(-0.5f, 0.5f);
  for (float& v : b1) v = rng.uniform(-0.1f, 0.1f);
  const k::Conv2dShape s1{64, 64, 1, 16, 3, 1, 1};
  k::conv2d_f32(s1, x.data(), w1.data(), b1.data(), k::Act::kRelu, y1.data());
  h.add(y1);
  std::vector<float> w2(3 * 3 * 16 * 32), b2(32), y2(32 * 32 * 32);
  for (float& v : w2) v = rng.uniform(-0.2f, 0.2f);
  for (float& v : b2) v = rng.uniform(-0.1f, 0.1f);
  const k::Conv2dShape s2{64, 64, 16, 32, 3, 2, 1};
  k::conv2d_f32(s2, y1.data(), w2.data(), b2.data(), k::Act::kRelu, y2.data());
  h.add(y2);
  std::vector<float> wf(1024 * 37), bf(37), yf(37);
  for (float& v : wf) v = rng.uniform(-0.1f, 0.1f);
  for (float& v : bf) v = rng.uniform(-0.1f, 0.1f);
  k::fc_f32(1024, 37, y2.data(), wf.data(), bf.data(), k::Act::kNone, yf.data());
  h.add(yf);
  std::vector<float> sm(37);
  k::softmax_f32(37, yf.data(), sm.data());
  h.add(sm);
  k::elu_f32(37, 1.0f, yf.data());
  h.add(yf);
  std::vector<float> pooled(16 * 16 * 32), avg(32);
  k::maxpool2x2_f32(32, 32, 32, y2.data(), pooled.data());
  k::global_avgpool_f32(32, 32, 32, y2.data(), avg.data());
  h.add(pooled);
  h.add(avg);
  // Shape decode at the default size.
  const int d = 64, nv = 32 * 32 * 32;
  std::vector<int8_t> basis(std::size_t(d) * nv);
  for (auto& v : basis) v = int8_t(int(rng.next() % 255) - 127);
  std::vector<float> scale(d), coeff(d), mean(nv), out(nv);
  for (float& v : scale) v = rng.uniform(1e-3f, 1e-2f);
  for (float& v : coeff) v = rng.uniform(-3, 3);
  for (float& v : mean) v = rng.uniform(0, 1);
  k::decode_s8_f32(d, nv, basis.data(), scale.data(), mean.data(), coeff.data(), out.data());
  h.add(out);
  check("nn_decode", h);
}
