// EDT / SDF against an O(n^2) brute force, every SIMD variant bit for bit
// against the reference, the error codes, and the Frobenius error's fixed
// summation order.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/sdf.h"

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

const Isa kAllIsa[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kNeon};

// Squared distance to the nearest pixel with (mask != 0) == target, by trying
// every pixel; kEdtInfSq when there is none.
std::vector<int32_t> brute_sq(const std::vector<uint8_t>& m, int w, int h, bool target) {
  std::vector<int32_t> out(std::size_t(w) * h, kEdtInfSq);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int32_t best = kEdtInfSq;
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u)
          if ((m[v * w + u] != 0) == target) {
            const int32_t d = (x - u) * (x - u) + (y - v) * (y - v);
            if (d < best) best = d;
          }
      out[y * w + x] = best;
    }
  return out;
}

struct Case {
  int w, h;
  std::vector<uint8_t> mask;
};

// Masks of several kinds: random densities, blobs, single pixels, full rows
// and columns, 1-pixel-wide images; mask values other than 0/1 too.
Case random_case(std::mt19937& rng, int max_dim) {
  std::uniform_int_distribution<int> dim(1, max_dim);
  Case c;
  const int shape = int(rng() % 8);
  c.w = shape == 6 ? 1 : dim(rng);
  c.h = shape == 7 ? 1 : dim(rng);
  c.mask.assign(std::size_t(c.w) * c.h, 0);
  const uint8_t on = uint8_t(1 + rng() % 255);
  const int kind = int(rng() % 6);
  if (kind == 0) {  // single pixel
    c.mask[rng() % c.mask.size()] = on;
  } else if (kind == 1) {  // full rows or columns
    const int n = 1 + int(rng() % 3);
    for (int k = 0; k < n; ++k) {
      if (rng() & 1) {
        const int y = int(rng() % c.h);
        for (int x = 0; x < c.w; ++x) c.mask[y * c.w + x] = on;
      } else {
        const int x = int(rng() % c.w);
        for (int y = 0; y < c.h; ++y) c.mask[y * c.w + x] = on;
      }
    }
  } else if (kind == 2) {  // a filled ellipse, like a silhouette
    const float cx = float(rng() % c.w), cy = float(rng() % c.h);
    const float rx = 0.5f + float(rng() % (c.w + 1)) / 2, ry = 0.5f + float(rng() % (c.h + 1)) / 2;
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        const float dx = (x - cx) / rx, dy = (y - cy) / ry;
        if (dx * dx + dy * dy <= 1.0f) c.mask[y * c.w + x] = on;
      }
  } else {  // random density
    const double p[] = {0.02, 0.3, 0.7, 0.98};
    std::bernoulli_distribution b(p[kind - 3 + (rng() % 2)]);
    for (auto& v : c.mask) v = b(rng) ? on : 0;
  }
  return c;
}

std::vector<uint8_t> scratch_for(int w, int h) {
  return std::vector<uint8_t>(sdf_scratch_bytes(w, h));
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

using SdfFn = Status (*)(const uint8_t*, int, int, float*, void*, std::size_t);

// The variant of isa by its own name. Called only where isa_available(isa):
// an ISA this build lacks never reaches the default.
SdfFn variant(Isa isa) {
  switch (isa) {
#if defined(HBEO_ARCH_X86)
    case Isa::kSse2: return sdf_f32_u8__sse2;
    case Isa::kAvx2: return sdf_f32_u8__avx2;
#endif
#if defined(HBEO_ARCH_ARM)
    case Isa::kNeon: return sdf_f32_u8__neon;
#endif
    default: return sdf_f32_u8_ref;
  }
}

}  // namespace

TEST_CASE("edt_sq_u8 equals brute force on random masks", "[sdf]") {
  std::mt19937 rng(12345);
  int checked = 0;
  for (int t = 0; t < 1200; ++t) {
    const Case c = random_case(rng, t < 1000 ? 40 : 70);
    auto scratch = scratch_for(c.w, c.h);
    for (int target = 0; target < 2; ++target) {
      std::vector<int32_t> got(c.mask.size(), -7);
      REQUIRE(edt_sq_u8(c.mask.data(), c.w, c.h, uint8_t(target * 200), got.data(),
                        scratch.data(), scratch.size()) == Status::kOk);
      const auto want = brute_sq(c.mask, c.w, c.h, target != 0);
      INFO("case " << t << " " << c.w << "x" << c.h << " target " << target);
      REQUIRE(got == want);
      ++checked;
    }
  }
  CHECK(checked == 2400);
}

TEST_CASE("sdf_f32_u8: sign convention and brute force, every variant bit-identical",
          "[sdf]") {
  std::mt19937 rng(777);
  int signed_cases = 0;
  for (int t = 0; t < 1500; ++t) {
    Case c = random_case(rng, t < 1200 ? 40 : 70);
    const auto d_out = brute_sq(c.mask, c.w, c.h, true);
    const auto d_in = brute_sq(c.mask, c.w, c.h, false);
    const bool no_obj = d_out[0] == kEdtInfSq, no_bg = d_in[0] == kEdtInfSq;
    const Status want_status =
        no_obj ? Status::kEmptyMask : (no_bg ? Status::kDegenerateMask : Status::kOk);
    auto scratch = scratch_for(c.w, c.h);
    std::vector<float> ref(c.mask.size(), 0.0f);
    INFO("case " << t << " " << c.w << "x" << c.h);
    REQUIRE(sdf_f32_u8_ref(c.mask.data(), c.w, c.h, ref.data(), scratch.data(), scratch.size()) ==
            want_status);
    if (want_status != Status::kOk) continue;
    ++signed_cases;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const bool obj = c.mask[i] != 0;
      const float want = obj ? -std::sqrt(float(d_in[i])) : std::sqrt(float(d_out[i]));
      REQUIRE(std::memcmp(&ref[i], &want, 4) == 0);
      REQUIRE(std::fabs(ref[i]) >= 1.0f);
      REQUIRE((ref[i] < 0) == obj);
    }
    for (Isa isa : kAllIsa) {
      if (!isa_available(isa)) continue;
      // Dirty scratch and output: a variant must not rely on zeroed memory.
      std::fill(scratch.begin(), scratch.end(), uint8_t(0xA5));
      std::vector<float> got(c.mask.size() + 1, 12345.0f);
      REQUIRE(variant(isa)(c.mask.data(), c.w, c.h, got.data(), scratch.data(),
                           scratch.size()) == Status::kOk);
      CHECK(got.back() == 12345.0f);  // nothing written past w*h
      got.pop_back();
      INFO("isa " << isa_name(isa));
      REQUIRE(same_bits(got, ref));
      REQUIRE(isa_force(isa));
      std::vector<float> disp(c.mask.size(), 0.0f);
      REQUIRE(sdf_f32_u8(c.mask.data(), c.w, c.h, disp.data(), scratch.data(), scratch.size()) ==
              Status::kOk);
      REQUIRE(same_bits(disp, ref));
    }
  }
  isa_force(Isa::kScalar);
  CHECK(signed_cases > 1000);
}

TEST_CASE("sdf_f32_u8 on the crop size and the bound", "[sdf]") {
  // 64x64 silhouettes (the estimator's case) and the largest allowed image.
  std::mt19937 rng(99);
  const int sizes[][2] = {{64, 64}, {63, 65}, {128, 128}, {kSdfMaxDim, kSdfMaxDim}, {kSdfMaxDim, 1}};
  for (const auto& s : sizes) {
    const int w = s[0], h = s[1];
    std::vector<uint8_t> m(std::size_t(w) * h, 0);
    for (int k = 0; k < 3; ++k) {  // a few random rectangles
      const int x0 = int(rng() % w), y0 = int(rng() % h);
      const int x1 = x0 + int(rng() % (w - x0)) / 2, y1 = y0 + int(rng() % (h - y0)) / 2;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) m[y * w + x] = 1;
    }
    m[0] = 0;
    m[m.size() - 1] = 1;
    auto scratch = scratch_for(w, h);
    std::vector<float> ref(m.size());
    REQUIRE(sdf_f32_u8_ref(m.data(), w, h, ref.data(), scratch.data(), scratch.size()) ==
            Status::kOk);
    std::vector<int32_t> d_out(m.size()), d_in(m.size());
    REQUIRE(edt_sq_u8(m.data(), w, h, 1, d_out.data(), scratch.data(), scratch.size()) ==
            Status::kOk);
    REQUIRE(edt_sq_u8(m.data(), w, h, 0, d_in.data(), scratch.data(), scratch.size()) ==
            Status::kOk);
    if (w * h <= 128 * 128) {
      REQUIRE(d_out == brute_sq(m, w, h, true));
      REQUIRE(d_in == brute_sq(m, w, h, false));
    }
    for (Isa isa : kAllIsa) {
      if (!isa_available(isa)) continue;
      std::vector<float> got(m.size());
      REQUIRE(variant(isa)(m.data(), w, h, got.data(), scratch.data(), scratch.size()) ==
              Status::kOk);
      INFO(w << "x" << h << " isa " << isa_name(isa));
      REQUIRE(same_bits(got, ref));
    }
  }
}

namespace {

// Masks that make the row search run long, stop at once, or exhaust one side
// first: single pixels (often at a corner), far-apart pixels, 1-pixel lines in
// every direction, small and large convex blobs, non-convex shapes (rings, U
// shapes, combs), one background pixel in a full image, sparse and dense
// noise. Sizes 2..kSdfMaxDim, biased to the multiples of 8 and their
// neighbours.
Case stop_rule_case(std::mt19937& rng, int t) {
  static const int kDims[] = {2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 33, 63, 64, 65, 100, 127, 128, 129,
                              200, 255, kSdfMaxDim};
  const int n_dims = int(sizeof(kDims) / sizeof(kDims[0]));
  // Mostly up to 129 (the row search is exercised by any size); every 8th
  // case up to kSdfMaxDim.
  const int n_pick = t % 8 == 0 ? n_dims : 18;
  auto dim = [&] {
    return rng() % 3 == 0 ? 2 + int(rng() % (n_pick == n_dims ? kSdfMaxDim - 1 : 128))
                          : kDims[rng() % n_pick];
  };
  Case c;
  c.w = dim();
  c.h = dim();
  const int w = c.w, h = c.h;
  c.mask.assign(std::size_t(w) * h, 0);
  const uint8_t on = uint8_t(1 + rng() % 255);
  auto set = [&](int x, int y, uint8_t v) {
    if (x >= 0 && x < w && y >= 0 && y < h) c.mask[std::size_t(y) * w + x] = v;
  };
  auto rx = [&] { return int(rng() % w); };
  auto ry = [&] { return int(rng() % h); };
  const int kind = t % 12;
  if (kind == 0) {  // one pixel, at a corner half the time
    const bool corner = rng() & 1;
    set(corner ? (rng() & 1 ? 0 : w - 1) : rx(), corner ? (rng() & 1 ? 0 : h - 1) : ry(), on);
  } else if (kind == 1) {  // a few pixels far apart
    const int n = 2 + int(rng() % 3);
    for (int k = 0; k < n; ++k) set(rx(), ry(), on);
  } else if (kind == 2) {  // 1-pixel lines: horizontal, vertical, diagonal
    const int n = 1 + int(rng() % 3);
    for (int k = 0; k < n; ++k) {
      const int dir = int(rng() % 4), x0 = rx(), y0 = ry(), len = 1 + int(rng() % (w + h));
      for (int s = 0; s < len; ++s) {
        const int dx = dir == 0 ? s : (dir == 1 ? 0 : s), dy = dir == 0 ? 0 : (dir == 3 ? -s : s);
        set(x0 + dx, y0 + dy, on);
      }
    }
  } else if (kind == 3 || kind == 4) {  // a convex blob: ellipse or rectangle, small or large
    const bool small = kind == 3;
    const float cx = float(rx()), cy = float(ry());
    const float ax = 0.5f + float(rng() % (small ? 4 : w + 1)) / 2;
    const float ay = 0.5f + float(rng() % (small ? 4 : h + 1)) / 2;
    const bool rect = rng() & 1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float dx = (float(x) - cx) / ax, dy = (float(y) - cy) / ay;
        if (rect ? (dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1) : dx * dx + dy * dy <= 1.0f)
          set(x, y, on);
      }
  } else if (kind == 5) {  // a ring
    const float cx = float(rx()), cy = float(ry());
    const float r1 = 1.0f + float(rng() % (w + h)) / 3, r0 = r1 * float(rng() % 90) / 100;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float dx = float(x) - cx, dy = float(y) - cy, r2 = dx * dx + dy * dy;
        if (r2 <= r1 * r1 && r2 >= r0 * r0) set(x, y, on);
      }
  } else if (kind == 6) {  // a U shape (or its rotation) with a thin or thick wall
    const int x0 = rx(), y0 = ry(), x1 = x0 + int(rng() % w), y1 = y0 + int(rng() % h);
    const int t_wall = 1 + int(rng() % 4);
    const int open = int(rng() % 4);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const bool l = x < x0 + t_wall, r = x > x1 - t_wall, top = y < y0 + t_wall,
                   bot = y > y1 - t_wall;
        const bool wall = (l && open != 0) || (r && open != 1) || (top && open != 2) ||
                          (bot && open != 3);
        if (wall) set(x, y, on);
      }
  } else if (kind == 7) {  // a comb: bars with gaps, across x or across y
    const bool across_x = rng() & 1;
    const int period = 2 + int(rng() % 9), width = 1 + int(rng() % (period - 1));
    const int len = int(rng() % (across_x ? h : w)) + 1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int along = across_x ? x : y, other = across_x ? y : x;
        if (along % period < width && other < len) set(x, y, on);
      }
  } else if (kind == 8) {  // one background pixel (or a few) in a full image
    std::fill(c.mask.begin(), c.mask.end(), on);
    const int n = 1 + int(rng() % 2);
    for (int k = 0; k < n; ++k) set(rx(), ry(), 0);
  } else if (kind == 9) {  // sparse or dense noise
    std::bernoulli_distribution b(rng() & 1 ? 0.01 : 0.995);
    for (auto& v : c.mask) v = b(rng) ? on : 0;
  } else if (kind == 10) {  // two blobs of either side: object with a hole, blob beside it
    const float cx = float(rx()), cy = float(ry()), r = 1.0f + float(rng() % (w + h)) / 4;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float dx = float(x) - cx, dy = float(y) - cy;
        if (dx * dx + dy * dy <= r * r) set(x, y, on);
      }
    const int hx = rx(), hy = ry(), hr = int(rng() % 3);
    for (int y = hy - hr; y <= hy + hr; ++y)
      for (int x = hx - hr; x <= hx + hr; ++x) set(x, y, 0);
    set(rx(), ry(), on);
  } else {  // the shared generator's kinds, at these sizes
    Case r = random_case(rng, 40);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) set(x, y, r.mask[std::size_t(y % r.h) * r.w + (x % r.w)]);
  }
  return c;
}

}  // namespace

TEST_CASE("sdf_f32_u8: every variant bit-identical on masks that stress the row search",
          "[sdf]") {
  std::mt19937 rng(20261218);
  int compared = 0;
  for (int t = 0; t < 480; ++t) {
    const Case c = stop_rule_case(rng, t);
    auto scratch = scratch_for(c.w, c.h);
    std::vector<float> ref(c.mask.size(), 0.0f);
    const Status st =
        sdf_f32_u8_ref(c.mask.data(), c.w, c.h, ref.data(), scratch.data(), scratch.size());
    INFO("case " << t << " kind " << t % 12 << " " << c.w << "x" << c.h);
    if (st != Status::kOk) {
      REQUIRE((st == Status::kEmptyMask || st == Status::kDegenerateMask));
      continue;
    }
    for (Isa isa : kAllIsa) {
      if (!isa_available(isa)) continue;
      INFO("isa " << isa_name(isa));
      // Dirty scratch: the row buffers and sentinels must not rely on it.
      std::fill(scratch.begin(), scratch.end(), uint8_t(0x5A + t));
      std::vector<float> got(c.mask.size() + 1, -777.0f);
      REQUIRE(variant(isa)(c.mask.data(), c.w, c.h, got.data(), scratch.data(),
                           scratch.size()) == Status::kOk);
      CHECK(got.back() == -777.0f);
      got.pop_back();
      REQUIRE(same_bits(got, ref));
      ++compared;
    }
  }
  CHECK(compared > 400);
}

TEST_CASE("sdf error codes", "[sdf]") {
  const int w = 9, h = 7;
  std::vector<uint8_t> m(w * h, 0);
  m[20] = 1;
  std::vector<float> out(w * h);
  std::vector<int32_t> sq(w * h);
  auto scratch = scratch_for(w, h);
  const std::size_t n = scratch.size();
  CHECK(sdf_scratch_bytes(0, 5) == 0);
  CHECK(sdf_scratch_bytes(5, kSdfMaxDim + 1) == 0);
  CHECK(sdf_scratch_bytes(1, 1) > 0);
  for (Isa isa : kAllIsa) {
    if (!isa_available(isa)) continue;
    SdfFn f = variant(isa);
    INFO("isa " << isa_name(isa));
    CHECK(f(nullptr, w, h, out.data(), scratch.data(), n) == Status::kInvalidArgument);
    CHECK(f(m.data(), w, h, nullptr, scratch.data(), n) == Status::kInvalidArgument);
    CHECK(f(m.data(), 0, h, out.data(), scratch.data(), n) == Status::kInvalidArgument);
    CHECK(f(m.data(), w, -3, out.data(), scratch.data(), n) == Status::kInvalidArgument);
    CHECK(f(m.data(), kSdfMaxDim + 1, h, out.data(), scratch.data(), n) == Status::kSizeTooLarge);
    CHECK(f(m.data(), w, kSdfMaxDim + 1, out.data(), scratch.data(), n) == Status::kSizeTooLarge);
    CHECK(f(m.data(), w, h, out.data(), nullptr, n) == Status::kScratchTooSmall);
    CHECK(f(m.data(), w, h, out.data(), scratch.data(), n - 1) == Status::kScratchTooSmall);
    std::vector<uint8_t> empty(w * h, 0), full(w * h, 3);
    CHECK(f(empty.data(), w, h, out.data(), scratch.data(), n) == Status::kEmptyMask);
    CHECK(f(full.data(), w, h, out.data(), scratch.data(), n) == Status::kDegenerateMask);
    CHECK(f(m.data(), w, h, out.data(), scratch.data(), n) == Status::kOk);
  }
  CHECK(edt_sq_u8(nullptr, w, h, 1, sq.data(), scratch.data(), n) == Status::kInvalidArgument);
  CHECK(edt_sq_u8(m.data(), w, h, 1, nullptr, scratch.data(), n) == Status::kInvalidArgument);
  CHECK(edt_sq_u8(m.data(), w, 0, 1, sq.data(), scratch.data(), n) == Status::kInvalidArgument);
  CHECK(edt_sq_u8(m.data(), 300, h, 1, sq.data(), scratch.data(), n) == Status::kSizeTooLarge);
  CHECK(edt_sq_u8(m.data(), w, h, 1, sq.data(), scratch.data(), n - 1) == Status::kScratchTooSmall);
  // No target pixel at all: every distance is kEdtInfSq, not an error.
  std::vector<uint8_t> empty(w * h, 0);
  REQUIRE(edt_sq_u8(empty.data(), w, h, 1, sq.data(), scratch.data(), n) == Status::kOk);
  for (int32_t v : sq) CHECK(v == kEdtInfSq);
  // A misaligned scratch pointer of the stated size still suffices.
  std::vector<uint8_t> big(n + 1);
  CHECK(sdf_f32_u8_ref(m.data(), w, h, out.data(), big.data() + 1, n) == Status::kOk);
}

TEST_CASE("sdf_error_frobenius: fixed order, every variant bit-identical", "[sdf]") {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<float> val(-60.0f, 60.0f);
  for (int t = 0; t < 1500; ++t) {
    const int n = t < 100 ? t : int(rng() % 5000);
    std::vector<float> a(n + 1), b(n + 1);
    for (int i = 0; i < n; ++i) {
      a[i] = val(rng);
      b[i] = (rng() & 3) == 0 ? a[i] : val(rng);
    }
    // Odd offsets: the variants must not need aligned inputs.
    const float* pa = a.data() + (n > 0 && (t & 1) ? 1 : 0);
    const float* pb = b.data();
    const int m = n > 0 && (t & 1) ? n - 1 : n;
    float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    double exact = 0.0;
    for (int i = 0; i < m; ++i) {
      const float d = pa[i] - pb[i];
      s[i % 8] = s[i % 8] + d * d;
      exact += double(pa[i] - pb[i]) * double(pa[i] - pb[i]);
    }
    const float want =
        std::sqrt(((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])));
    for (Isa isa : kAllIsa) {
      if (!isa_force(isa)) continue;
      const float got = sdf_error_frobenius(pa, pb, m);
      INFO("n " << m << " isa " << isa_name(isa));
      REQUIRE(std::memcmp(&got, &want, 4) == 0);
    }
    REQUIRE(std::fabs(double(want) - std::sqrt(exact)) <= 1e-4 * std::sqrt(exact) + 1e-6);
  }
  for (Isa isa : kAllIsa) {
    if (!isa_force(isa)) continue;
    float x = 1.0f;
    CHECK(sdf_error_frobenius(nullptr, &x, 1) < 0.0f);
    CHECK(sdf_error_frobenius(&x, nullptr, 1) < 0.0f);
    CHECK(sdf_error_frobenius(&x, &x, -1) < 0.0f);
    CHECK(sdf_error_frobenius(&x, &x, 0) == 0.0f);
  }
  isa_force(Isa::kScalar);
}

namespace {

// A fixed 64x64 silhouette from integer arithmetic only (no libm, no <random>
// distributions), so it is the same mask on every platform.
std::vector<uint8_t> golden_mask(int shift) {
  std::vector<uint8_t> m(64 * 64, 0);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const int dx = x - 30 - shift, dy = y - 34;
      const bool ellipse = 4 * dx * dx + 9 * dy * dy <= 4 * 9 * 140;
      const bool bar = y >= 40 && y < 48 && x >= 6 + shift && x < 58;
      m[y * 64 + x] = (ellipse || bar) ? 1 : 0;
    }
  return m;
}

uint64_t fnv1a(const void* p, std::size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<const uint8_t*>(p)[i]) * 1099511628211ull;
  return h;
}

}  // namespace

TEST_CASE("sdf golden bits: the same on every build and architecture", "[sdf]") {
  // Values recorded on x86-64; the aarch64 build under qemu must reproduce them.
  const auto m0 = golden_mask(0), m1 = golden_mask(3);
  auto scratch = scratch_for(64, 64);
  for (Isa isa : kAllIsa) {
    if (!isa_force(isa)) continue;
    std::vector<float> a(64 * 64), b(64 * 64);
    REQUIRE(sdf_f32_u8(m0.data(), 64, 64, a.data(), scratch.data(), scratch.size()) == Status::kOk);
    REQUIRE(sdf_f32_u8(m1.data(), 64, 64, b.data(), scratch.data(), scratch.size()) == Status::kOk);
    const float e = sdf_error_frobenius(a.data(), b.data(), 64 * 64);
    uint32_t e_bits;
    std::memcpy(&e_bits, &e, 4);
    INFO("isa " << isa_name(isa) << " e " << e);
    CHECK(fnv1a(a.data(), a.size() * 4) == 0xad470c4dceedb59cull);
    CHECK(fnv1a(b.data(), b.size() * 4) == 0x5e3864091ae149d4ull);
    CHECK(e_bits == 0x42c52ba8u);
  }
  isa_force(Isa::kScalar);
}
