// The signed field and the Frobenius error, written once over the ISA's
// vector traits V (simd/<isa>.h; instantiated in sdf__<isa>.cpp).
//
// Every distance here is an integer below 2^24, held exactly in a float, so
// min/add/mul on it are exact and the result equals the reference's bit for
// bit whatever the search order. The row pass is therefore not the reference's
// lower envelope but a vectorised exact minimum over a pruned window: with
// lanes across x, D(x) = min_i (x-i)^2 + g(i)^2, searched by growing offset
// |x-i| from each lane until no farther column can beat the lanes' best.
#pragma once
#include <cstring>

#include "sdf_internal.h"

namespace hbeo::kernels::sdf_detail {

// Sentinel for columns outside the row: above every value the row pass sees
// (f <= (w+h)^2 <= 2^18, every d <= f(x)), and k^2 + kSentinel < 2^24 for
// every offset k the search reaches (k < w + L), so sums stay exact.
constexpr float kSentinel = 4194304.0f;  // 2^22

// k^2 as floats for every offset the row search can reach (k < kSdfMaxDim + 8).
struct SquareTable {
  float v[kSdfMaxDim + 16];
  constexpr SquareTable() : v() {
    for (int k = 0; k < kSdfMaxDim + 16; ++k) v[k] = float(k * k);
  }
};
constexpr SquareTable kSquares{};

// Row pass of one row, one side: d = min_k k^2 + min(f(x-k), f(x+k)) for the
// L lanes x = x0.., by offset k = 1, 2, ... with unaligned loads (lane j
// reads x0+j-k and x0+j+k). d starts at f(x), the k = 0 candidate. b points
// at column x0 of a copy of the row with kSentinel in the L columns either
// side of [0, w); m is a lower bound on f over the row.
//
// Stopping rule: before offset k every candidate still unseen has offset
// k' >= k, so it is >= k^2 + m; once every lane has d <= k^2 + m none can
// lower any lane. Left columns are all seen once k >= x0 + L (lane L-1 read
// column x0+L-1-k < 0), right ones once k >= w - x0 (lane 0 read x0+k >= w);
// the loops below then search the other side alone and stop at its end. The
// loops test every second offset, so they may read one offset past a side's
// end: all reads stay within the sentinels (x0+j-k >= -L, x0+j+k <= w+L-1),
// which give k^2 + kSentinel and never win. Every value is an integer below
// 2^24, so min/add are exact and d is the exact minimum, the reference's
// value, whatever the order of the search.
//
// m is the whole row's minimum. Prefix / suffix minima over blocks of L
// columns (a bound for the unseen columns of each side alone) are as valid
// but, on bench/sdf_bench.cpp's silhouette, searched as many offsets in all and
// made the 64x64 field about a third slower; the row minimum alone saves
// about 10% against no m at all.
//
// Inlined into its two call sites: most searches end within a few offsets, so
// the call and its setup were a visible share of the row pass.
template <class V>
__attribute__((always_inline)) inline typename V::reg row_min(const float* b, int x0, int w,
                                                              typename V::reg d, float m) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  const T mv = V::set1(m);
  const float* sq = kSquares.v;
  const int left_end = x0 + L, right_end = w - x0;
  const int both_end = left_end < right_end ? left_end : right_end;
  // Two offsets per test; the second may pass a side's end by one, where its
  // reads are all sentinels (columns -L..-1 or w..w+L-1).
  int k = 1;
  for (; k < both_end; k += 2) {
    const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
    if (V::all_le(d, V::add(k0, mv))) return d;
    const T c0 = V::add(k0, V::min(V::loadu(b - k), V::loadu(b + k)));
    const T c1 = V::add(k1, V::min(V::loadu(b - k - 1), V::loadu(b + k + 1)));
    d = V::min(d, V::min(c0, c1));
  }
  if (left_end > right_end) {
    for (; k < left_end; k += 2) {
      const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
      if (V::all_le(d, V::add(k0, mv))) return d;
      d = V::min(d, V::add(k0, V::loadu(b - k)));
      d = V::min(d, V::add(k1, V::loadu(b - k - 1)));
    }
  } else {
    for (; k < right_end; k += 2) {
      const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
      if (V::all_le(d, V::add(k0, mv))) return d;
      d = V::min(d, V::add(k0, V::loadu(b + k)));
      d = V::min(d, V::add(k1, V::loadu(b + k + 1)));
    }
  }
  return d;
}

// row_min for the same block of two rows (buffers ba, bb; bounds ma, mb):
// one loop, tested on both, so one data-dependent exit instead of two. Each
// row's d is its own exact minimum by row_min's argument; the loop only runs
// until both rows' rules hold.
template <class V>
__attribute__((always_inline)) inline void row_min2(const float* ba, const float* bb, int x0, int w,
                                                    typename V::reg& da, typename V::reg& db,
                                                    float ma, float mb) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  const T mva = V::set1(ma), mvb = V::set1(mb);
  const float* sq = kSquares.v;
  const int left_end = x0 + L, right_end = w - x0;
  const int both_end = left_end < right_end ? left_end : right_end;
  int k = 1;
  for (; k < both_end; k += 2) {
    const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
    if ((int(V::all_le(da, V::add(k0, mva))) & int(V::all_le(db, V::add(k0, mvb)))) != 0) return;
    const T a0 = V::add(k0, V::min(V::loadu(ba - k), V::loadu(ba + k)));
    const T a1 = V::add(k1, V::min(V::loadu(ba - k - 1), V::loadu(ba + k + 1)));
    const T b0 = V::add(k0, V::min(V::loadu(bb - k), V::loadu(bb + k)));
    const T b1 = V::add(k1, V::min(V::loadu(bb - k - 1), V::loadu(bb + k + 1)));
    da = V::min(da, V::min(a0, a1));
    db = V::min(db, V::min(b0, b1));
  }
  if (left_end > right_end) {
    for (; k < left_end; k += 2) {
      const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
      if ((int(V::all_le(da, V::add(k0, mva))) & int(V::all_le(db, V::add(k0, mvb)))) != 0) return;
      da = V::min(da, V::min(V::add(k0, V::loadu(ba - k)), V::add(k1, V::loadu(ba - k - 1))));
      db = V::min(db, V::min(V::add(k0, V::loadu(bb - k)), V::add(k1, V::loadu(bb - k - 1))));
    }
  } else {
    for (; k < right_end; k += 2) {
      const T k0 = V::set1(sq[k]), k1 = V::set1(sq[k + 1]);
      if ((int(V::all_le(da, V::add(k0, mva))) & int(V::all_le(db, V::add(k0, mvb)))) != 0) return;
      da = V::min(da, V::min(V::add(k0, V::loadu(ba + k)), V::add(k1, V::loadu(ba + k + 1))));
      db = V::min(db, V::min(V::add(k0, V::loadu(bb + k)), V::add(k1, V::loadu(bb + k + 1))));
    }
  }
}

template <class V>
Status sdf_simd(const uint8_t* mask, int w, int h, float* out, void* scratch,
                std::size_t scratch_len) {
  using T = typename V::reg;
  constexpr int L = V::kLanes;
  Status st = check_args(mask, w, h, out, scratch, scratch_len);
  if (st != Status::kOk) return st;

  const int ws = padded_stride(w);
  float* p_obj = reinterpret_cast<float*>(align_scratch(scratch));  // g_obj
  float* p_bg = p_obj + std::size_t(ws) * std::size_t(h);           // g_bg
  const T inf = V::set1(float(w + h));  // as in the reference: never wins
  const T one = V::set1(1.0f);
  const T zero = V::set1(0.0f);

  // Column pass, top-down half: the distance to the nearest object (g_obj)
  // and background (g_bg) pixel above or at (x, y), capped at inf, row by row
  // so that the blocks of a row are independent.
  auto is_obj_at = [&](const uint8_t* row, int x0) {
    if (x0 + L <= w) return V::mask_nonzero_u8(row + x0);
    uint8_t tmp[L] = {};
    if (x0 < w) std::memcpy(tmp, row + x0, std::size_t(w - x0));
    return V::mask_nonzero_u8(tmp);
  };
  // The object pixels are counted on the way (pad lanes are never object),
  // for check_mask_sides' two codes (a lane counts at most h * ws / L <= 2^14,
  // exactly). Only scratch is written before they are returned.
  T n_obj = zero;
  for (int x0 = 0; x0 < ws; x0 += L) {
    const T is_obj = is_obj_at(mask, x0);
    n_obj = V::add(n_obj, V::and_(is_obj, one));
    V::store(p_obj + x0, V::andnot(is_obj, inf));
    V::store(p_bg + x0, V::and_(is_obj, inf));
  }
  for (int y = 1; y < h; ++y) {
    const uint8_t* row = mask + y * w;
    float* go = p_obj + y * ws;
    float* gb = p_bg + y * ws;
    for (int x0 = 0; x0 < ws; x0 += L) {
      const T is_obj = is_obj_at(row, x0);
      n_obj = V::add(n_obj, V::and_(is_obj, one));
      V::store(go + x0, V::andnot(is_obj, V::min(V::add(V::load(go - ws + x0), one), inf)));
      V::store(gb + x0, V::and_(is_obj, V::min(V::add(V::load(gb - ws + x0), one), inf)));
    }
  }
  {
    float lanes[L];
    V::storeu(lanes, n_obj);
    int objects = 0;
    for (int j = 0; j < L; ++j) objects += int(lanes[j]);
    if (objects == 0) return Status::kEmptyMask;
    if (objects == w * h) return Status::kDegenerateMask;
  }

  // Bottom-up: the column pass's other half, then the row pass and sign.
  // build() finishes row y: its final g (min of the top-down value and row
  // y+1's g plus 1) goes back into the plane for row y-1, and its square into
  // a sentinel-padded buffer per side (kSentinel on the pad lanes past w),
  // with the row's minimum. The buffers live in the reference's row space
  // (3*kSdfMaxDim int32, unused here): two rows' worth, 4 buffers of
  // ws + 2L floats, fit while ws <= 176 (AVX2) or 184 (4 lanes), and rows are
  // then searched in pairs, one loop and one exit for the same block of two
  // rows (neighbouring rows search about as far); wider images go one row at
  // a time.
  float* bufs = p_bg + std::size_t(ws) * std::size_t(h) + L;
  const int bstride = ws + 2 * L;
  const bool pairs = 4 * bstride <= 3 * kSdfMaxDim;
  float* buf[2][2] = {{bufs, bufs + bstride}, {bufs + 2 * bstride, bufs + 3 * bstride}};
  for (int r = 0; r < (pairs ? 2 : 1); ++r)
    for (int sd = 0; sd < 2; ++sd) {
      for (int i = -L; i < 0; ++i) buf[r][sd][i] = kSentinel;
      for (int i = ws; i < ws + L; ++i) buf[r][sd][i] = kSentinel;
    }
  const T sent = V::set1(kSentinel);
  const int full = w / L * L;  // blocks before this one have no pad lanes
  auto build = [&](int y, float* bo, float* bbg, float& m_obj, float& m_bg) {
    float* go = p_obj + y * ws;
    float* gb = p_bg + y * ws;
    T mn_obj = sent, mn_bg = sent;
    for (int x0 = 0; x0 < ws; x0 += L) {
      T o = V::load(go + x0), b = V::load(gb + x0);
      if (y < h - 1) {
        o = V::min(o, V::add(V::load(go + ws + x0), one));
        b = V::min(b, V::add(V::load(gb + ws + x0), one));
        V::store(go + x0, o);
        V::store(gb + x0, b);
      }
      T so = V::mul(o, o), sb = V::mul(b, b);
      if (x0 >= full) {
        const T lane_ok = V::first_lanes(w - x0);
        so = V::select(lane_ok, so, sent);
        sb = V::select(lane_ok, sb, sent);
      }
      V::store(bo + x0, so);
      V::store(bbg + x0, sb);
      mn_obj = V::min(mn_obj, so);
      mn_bg = V::min(mn_bg, sb);
    }
    m_obj = -V::hmax(V::neg(mn_obj));
    m_bg = -V::hmax(V::neg(mn_bg));
  };
  // f of a block from a buffer: > 0 exactly on the lanes of the other side
  // (f_obj on background, f_bg on object lanes), 0 on pad lanes. On the lanes
  // where f is 0, d stays 0 and never holds a search open.
  auto load_f = [&](const float* b, int x0) {
    T f = V::load(b + x0);
    if (x0 >= full) f = V::and_(V::first_lanes(w - x0), f);
    return f;
  };
  // sqrt(d_out) - 0 on background, 0 - sqrt(d_in) on the object: both exact,
  // so a sign flip gives the reference's bits. One of d_out, d_in is 0 on
  // every lane, so their sum is exact and is the other one.
  auto emit = [&](int y, int x0, T fo, T d_out, T d_in) {
    const T is_bg = V::gt(fo, zero);
    const T s = V::sqrt(V::add(d_out, d_in));
    const T v = V::select(is_bg, s, V::neg(s));
    float* orow = out + y * w;
    if (x0 + L <= w) {
      V::storeu(orow + x0, v);
    } else {
      float tmp[L];
      V::storeu(tmp, v);
      std::memcpy(orow + x0, tmp, sizeof(float) * std::size_t(w - x0));
    }
  };
  int y = h - 1;
  for (; pairs && y >= 1; y -= 2) {
    float ma_o, ma_b, mb_o, mb_b;
    build(y, buf[0][0], buf[0][1], ma_o, ma_b);
    build(y - 1, buf[1][0], buf[1][1], mb_o, mb_b);
    for (int x0 = 0; x0 < w; x0 += L) {
      const T fao = load_f(buf[0][0], x0), fab = load_f(buf[0][1], x0);
      const T fbo = load_f(buf[1][0], x0), fbb = load_f(buf[1][1], x0);
      T dao = fao, dab = fab, dbo = fbo, dbb = fbb;
      const bool nao = !V::all_le(fao, zero), nbo = !V::all_le(fbo, zero);
      if (nao && nbo) {
        row_min2<V>(buf[0][0] + x0, buf[1][0] + x0, x0, w, dao, dbo, ma_o, mb_o);
      } else if (nao) {
        dao = row_min<V>(buf[0][0] + x0, x0, w, fao, ma_o);
      } else if (nbo) {
        dbo = row_min<V>(buf[1][0] + x0, x0, w, fbo, mb_o);
      }
      const bool nab = !V::all_le(fab, zero), nbb = !V::all_le(fbb, zero);
      if (nab && nbb) {
        row_min2<V>(buf[0][1] + x0, buf[1][1] + x0, x0, w, dab, dbb, ma_b, mb_b);
      } else if (nab) {
        dab = row_min<V>(buf[0][1] + x0, x0, w, fab, ma_b);
      } else if (nbb) {
        dbb = row_min<V>(buf[1][1] + x0, x0, w, fbb, mb_b);
      }
      emit(y, x0, fao, dao, dab);
      emit(y - 1, x0, fbo, dbo, dbb);
    }
  }
  for (; y >= 0; --y) {  // the rest (row 0 of an odd h) or every row
    float m_o, m_b;
    build(y, buf[0][0], buf[0][1], m_o, m_b);
    for (int x0 = 0; x0 < w; x0 += L) {
      const T fo = load_f(buf[0][0], x0), fb = load_f(buf[0][1], x0);
      const T d_out = V::all_le(fo, zero) ? fo : row_min<V>(buf[0][0] + x0, x0, w, fo, m_o);
      const T d_in = V::all_le(fb, zero) ? fb : row_min<V>(buf[0][1] + x0, x0, w, fb, m_b);
      emit(y, x0, fo, d_out, d_in);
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
