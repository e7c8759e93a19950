// The signed field and the Frobenius error, written once over the ISA's
// vector traits V (simd/<isa>.h; instantiated in sdf__<isa>.cpp).
//
// Every distance here is an integer below 2^24, held exactly in a float, so
// min/add/mul on it are exact and the result equals the reference's bit for
// bit whatever the search order. The row pass is therefore not the reference's
// lower envelope but a vectorised exact minimum over a pruned window: with
// lanes across x, D(x) = min_i (x-i)^2 + g(i)^2, searched outwards from each
// block of lanes until no farther column can beat the lanes' current best.
#pragma once
#include <cstring>

#include "sdf_internal.h"

namespace hbeo::kernels::sdf_detail {

// min_i (x-i)^2 + f[i] for the L lanes x = x0.., searching outwards from the
// block: once every lane's best d <= r^2, no i at distance >= r can win. d
// starts at f(x), the i = x candidate.
template <class V>
typename V::reg row_min(const float* f, int w, int x0, typename V::reg d) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  const T one = V::set1(1.0f);
  // Lane offsets x - i kept as running vectors: no int-to-float per candidate.
  T dx = V::iota();
  const int in_hi = x0 + L - 1 < w - 1 ? x0 + L - 1 : w - 1;
  for (int i = x0; i <= in_hi; ++i) {
    d = V::min(d, V::add(V::mul(dx, dx), V::set1(f[i])));
    dx = V::sub(dx, one);
  }
  T dl = V::add(V::iota(), one);  // x - (x0 - r) at r = 1
  T dr = dx;                      // x - (x0 + L - 1 + r) at r = 1
  T rf = one;
  for (int r = 1;; ++r) {
    const int left = x0 - r, right = x0 + L - 1 + r;
    if (left < 0 && right > w - 1) break;
    if (V::all_le(d, V::mul(rf, rf))) break;
    if (left >= 0) d = V::min(d, V::add(V::mul(dl, dl), V::set1(f[left])));
    if (right <= w - 1) d = V::min(d, V::add(V::mul(dr, dr), V::set1(f[right])));
    dl = V::add(dl, one);
    dr = V::sub(dr, one);
    rf = V::add(rf, one);
  }
  return d;
}

template <class V>
Status sdf_simd(const uint8_t* mask, int w, int h, float* out, void* scratch,
                std::size_t scratch_len) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  Status st = check_args(mask, w, h, out, scratch, scratch_len);
  if (st != Status::kOk) return st;
  st = check_mask_sides(mask, w, h);
  if (st != Status::kOk) return st;

  const int ws = padded_stride(w);
  float* p_obj = reinterpret_cast<float*>(align_scratch(scratch));  // g_obj^2
  float* p_bg = p_obj + std::size_t(ws) * std::size_t(h);           // g_bg^2
  const T inf = V::set1(float(w + h));  // as in the reference: never wins
  const T one = V::set1(1.0f);
  const T zero = V::set1(0.0f);

  // Column pass, lanes across x. Pad lanes end as 0 in both planes, which the
  // row pass reads as "neither side" and never stores.
  for (int x0 = 0; x0 < ws; x0 += L) {
    const int valid = w - x0 < L ? w - x0 : L;
    const T lane_ok = V::first_lanes(valid);
    T g_obj = inf, g_bg = inf;
    for (int y = 0; y < h; ++y) {
      const uint8_t* row = mask + y * w + x0;
      T is_obj;
      if (valid == L) {
        is_obj = V::mask_nonzero_u8(row);
      } else {
        uint8_t tmp[L] = {};
        if (valid > 0) std::memcpy(tmp, row, std::size_t(valid));
        is_obj = V::mask_nonzero_u8(tmp);
      }
      g_obj = V::andnot(is_obj, V::min(V::add(g_obj, one), inf));
      g_bg = V::and_(is_obj, V::min(V::add(g_bg, one), inf));
      V::store(p_obj + y * ws + x0, g_obj);
      V::store(p_bg + y * ws + x0, g_bg);
    }
    g_obj = inf;
    g_bg = inf;
    for (int y = h - 1; y >= 0; --y) {
      g_obj = V::min(V::load(p_obj + y * ws + x0), V::add(g_obj, one));
      g_bg = V::min(V::load(p_bg + y * ws + x0), V::add(g_bg, one));
      V::store(p_obj + y * ws + x0, V::and_(lane_ok, V::mul(g_obj, g_obj)));
      V::store(p_bg + y * ws + x0, V::and_(lane_ok, V::mul(g_bg, g_bg)));
    }
  }

  // Row pass and the sign, one block of L pixels at a time.
  for (int y = 0; y < h; ++y) {
    const float* f_obj = p_obj + y * ws;
    const float* f_bg = p_bg + y * ws;
    float* orow = out + y * w;
    for (int x0 = 0; x0 < w; x0 += L) {
      const T fo = V::load(f_obj + x0);  // > 0 exactly on background lanes
      const T fb = V::load(f_bg + x0);   // > 0 exactly on object lanes
      const T is_bg = V::gt(fo, zero);
      // On the other side's lanes (and pad lanes) f is 0, so d stays 0 there
      // and never holds the search open.
      const T d_out = V::hmax(fo) > 0.0f ? row_min<V>(f_obj, w, x0, fo) : fo;
      const T d_in = V::hmax(fb) > 0.0f ? row_min<V>(f_bg, w, x0, fb) : fb;
      // sqrt(d_out) - 0 on background, 0 - sqrt(d_in) on the object: both
      // exact, so a sign flip gives the reference's bits.
      const T s = V::sqrt(V::select(is_bg, d_out, d_in));
      const T v = V::select(is_bg, s, V::neg(s));
      if (x0 + L <= w) {
        V::storeu(orow + x0, v);
      } else {
        float tmp[L];
        V::storeu(tmp, v);
        std::memcpy(orow + x0, tmp, sizeof(float) * std::size_t(w - x0));
      }
    }
  }
  return Status::kOk;
}

// Lane j of the 8 partial sums holds indices i = j (mod 8), as in the reference.
template <class V>
float error_frobenius_simd(const float* a, const float* b, int n) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  constexpr int kAcc = 8 / L;
  if (a == nullptr || b == nullptr || n < 0) return kFrobeniusBadArg;
  T acc[kAcc];
  for (int j = 0; j < kAcc; ++j) acc[j] = V::set1(0.0f);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    for (int j = 0; j < kAcc; ++j) {
      const T d = V::sub(V::loadu(a + i + j * L), V::loadu(b + i + j * L));
      acc[j] = V::add(acc[j], V::mul(d, d));
    }
  }
  float s[8];
  for (int j = 0; j < kAcc; ++j) V::storeu(s + j * L, acc[j]);
  for (int k = 0; i < n; ++i, ++k) {
    const float d = a[i] - b[i];
    s[k] = s[k] + d * d;
  }
  return sqrt_ieee(combine8(s));
}

}  // namespace hbeo::kernels::sdf_detail
