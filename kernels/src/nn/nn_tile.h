// Shared body of the SIMD conv2d / fc variants (XNNPACK-style: one template
// over the ISA's vector traits V, simd/<isa>.h). Included only by the
// *__<isa>.cpp files; its contents have internal linkage so that each ISA's
// copy, compiled with its own flags, can never be merged with another one by
// the linker.
//
// Every output keeps the reference order of nn.h: acc = bias, then
// acc = acc + in * w over ky, kx, ci with padded taps skipped. Vectors run
// across output channels (or outputs of fc), never across the sum.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/nn.h"
#include "nn_check.h"

namespace hbeo::kernels {
namespace {

// Scalar fallback for channel tails; the same statements as conv2d_f32_ref.
inline float conv_one(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, int oy, int ox, int co) {
  float acc = bias != nullptr ? bias[co] : 0.0f;
  for (int ky = 0; ky < s.kernel; ++ky) {
    const int iy = oy * s.stride + ky - s.pad;
    if (iy < 0 || iy >= s.in_h) continue;
    for (int kx = 0; kx < s.kernel; ++kx) {
      const int ix = ox * s.stride + kx - s.pad;
      if (ix < 0 || ix >= s.in_w) continue;
      const float* ip = in + (static_cast<ptrdiff_t>(iy) * s.in_w + ix) * s.in_c;
      const float* wp = w + static_cast<ptrdiff_t>(ky * s.kernel + kx) * s.in_c * s.out_c + co;
      for (int ci = 0; ci < s.in_c; ++ci) {
        acc = acc + ip[ci] * wp[static_cast<ptrdiff_t>(ci) * s.out_c];
      }
    }
  }
  return act == Act::kRelu ? (acc > 0.0f ? acc : 0.0f) : acc;
}

// Starts a P x NB tile of accumulators at the bias (or zero).
template <class V, int P, int NB>
inline void load_bias_tile(const float* bias, int c0, typename V::reg (&acc)[P][NB]) {
  for (int nb = 0; nb < NB; ++nb) {
    const typename V::reg b = bias != nullptr ? V::loadu(bias + c0 + nb * V::kLanes) : V::zero();
    for (int p = 0; p < P; ++p) acc[p][nb] = b;
  }
}

// Stores a P x NB tile of accumulators (pixel stride oc floats), with the
// activation.
template <class V, int P, int NB>
inline void store_tile(typename V::reg (&acc)[P][NB], Act act, float* op, int oc) {
  for (int p = 0; p < P; ++p)
    for (int nb = 0; nb < NB; ++nb) {
      typename V::reg r = acc[p][nb];
      if (act == Act::kRelu) r = V::relu(r);
      V::storeu(op + static_cast<ptrdiff_t>(p) * oc + nb * V::kLanes, r);
    }
}

// in_c = 1 with a compile-time kernel edge (the first layer: a depth crop
// has one channel): the tap loop unrolls and the per-tap pointer arithmetic
// of the general tile, which dominates when each tap is one product, goes.
// Same sum order: ky, kx (ci = 0), padded taps skipped.
template <class V, int P, int NB, int K>
inline void conv_tile_c1(const Conv2dShape& s, const float* in,
                         const float* w, const float* bias, Act act,
                         float* out, int oy, int ox0, int c0, int ky0,
                         int ky1) {
  using R = typename V::reg;
  R acc[P][NB];
  load_bias_tile<V, P, NB>(bias, c0, acc);
  const ptrdiff_t oc = s.out_c;
  const int st = s.stride;
  const int ix_base = ox0 * st - s.pad;
  // Columns of the whole tile inside the input for every kx: no checks.
  const bool inside = ix_base >= 0 && ix_base + (P - 1) * st + K - 1 < s.in_w;
  for (int ky = ky0; ky < ky1; ++ky) {
    const float* row = in + static_cast<ptrdiff_t>(oy * st + ky - s.pad) * s.in_w;
    const float* wk = w + static_cast<ptrdiff_t>(ky) * K * oc + c0;
    for (int kx = 0; kx < K; ++kx) {
      R wv[NB];
      for (int nb = 0; nb < NB; ++nb) wv[nb] = V::loadu(wk + kx * oc + nb * V::kLanes);
      const int ix0 = ix_base + kx;
      for (int p = 0; p < P; ++p) {
        const int ix = ix0 + p * st;
        if (!inside && (ix < 0 || ix >= s.in_w)) continue;  // padded tap
        const R x = V::set1(row[ix]);
        for (int nb = 0; nb < NB; ++nb) {
          acc[p][nb] = V::add(acc[p][nb], V::mul(x, wv[nb]));
        }
      }
    }
  }
  store_tile<V, P, NB>(acc, act, out + (static_cast<ptrdiff_t>(oy) * s.out_w() + ox0) * oc + c0, oc);
}

// in_c = 1, stride 1, compile-time K, every tap of the tile inside the input
// (no column checks). Neighbouring pixels share input columns: column j of
// the tile's span is broadcast once and feeds pixel p = j - kx for each kx,
// so a row of K taps for P pixels costs P + K - 1 broadcasts instead of
// P * K. For a fixed pixel j ascends, so kx ascends: the sum order stays
// ky, kx of the reference.
template <class V, int P, int NB, int K>
inline void conv_tile_c1_s1(const Conv2dShape& s, const float* in,
                            const float* w, const float* bias, Act act,
                            float* out, int oy, int ox0, int c0, int ky0,
                            int ky1) {
  using R = typename V::reg;
  R acc[P][NB];
  load_bias_tile<V, P, NB>(bias, c0, acc);
  const ptrdiff_t oc = s.out_c;
  const int ix0 = ox0 - s.pad;
  for (int ky = ky0; ky < ky1; ++ky) {
    const float* row = in + static_cast<ptrdiff_t>(oy + ky - s.pad) * s.in_w + ix0;
    const float* wk = w + static_cast<ptrdiff_t>(ky) * K * oc + c0;
    for (int j = 0; j < P + K - 1; ++j) {
      const R x = V::set1(row[j]);
      for (int kx = 0; kx < K; ++kx) {
        const int p = j - kx;
        if (p < 0 || p >= P) continue;  // compile-time after unrolling
        for (int nb = 0; nb < NB; ++nb) {
          acc[p][nb] = V::add(acc[p][nb], V::mul(x, V::loadu(wk + kx * oc + nb * V::kLanes)));
        }
      }
    }
  }
  store_tile<V, P, NB>(acc, act, out + (static_cast<ptrdiff_t>(oy) * s.out_w() + ox0) * oc + c0, oc);
}

// One channel block of an output row for in_c = 1, stride 1, kernel K:
// border pixels (some tap outside the row) one at a time through the
// checked tile, the inside run in tiles of P and one shorter tile.
template <class V, int P, int NB, int K>
inline void conv_row_c1_s1(const Conv2dShape& s, const float* in,
                           const float* w, const float* bias, Act act,
                           float* out, int oy, int c0, int ky0, int ky1) {
  static_assert(P >= 1 && P <= 8, "remainder switch covers P <= 8");
  const int ow = s.out_w();
  // Pixel ox is inside when ox - pad >= 0 and ox - pad + K - 1 < in_w.
  int lo = s.pad < ow ? s.pad : ow;
  int hi = s.in_w - K + 1 + s.pad;  // first pixel past the inside run
  if (hi > ow) hi = ow;
  if (hi < lo) hi = lo;
  for (int ox = 0; ox < lo; ++ox) {
    conv_tile_c1<V, 1, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
  }
  int ox = lo;
  for (; ox + P <= hi; ox += P) {
    conv_tile_c1_s1<V, P, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
  }
  switch (hi - ox) {
    case 7: conv_tile_c1_s1<V, 7, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 6: conv_tile_c1_s1<V, 6, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 5: conv_tile_c1_s1<V, 5, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 4: conv_tile_c1_s1<V, 4, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 3: conv_tile_c1_s1<V, 3, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 2: conv_tile_c1_s1<V, 2, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 1: conv_tile_c1_s1<V, 1, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    default: break;
  }
  for (ox = hi; ox < ow; ++ox) {
    conv_tile_c1<V, 1, NB, K>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
  }
}

// P output pixels (ox0 .. ox0+P-1 of row oy) x NB vectors of channels from
// c0; taps ky in [ky0, ky1). Horizontal padding is handled per tap: pixels
// whose tap falls outside the input skip it (their accumulator is left
// alone), exactly like the reference, so border pixels need no slow path.
template <class V, int P, int NB>
inline void conv_tile(const Conv2dShape& s, const float* in, const float* w,
                      const float* bias, Act act, float* out, int oy, int ox0,
                      int c0, int ky0, int ky1) {
  if (s.in_c == 1 && s.kernel == 3) {
    conv_tile_c1<V, P, NB, 3>(s, in, w, bias, act, out, oy, ox0, c0, ky0, ky1);
    return;
  }
  using R = typename V::reg;
  R acc[P][NB];
  load_bias_tile<V, P, NB>(bias, c0, acc);
  const ptrdiff_t oc = s.out_c;
  const ptrdiff_t pix_step = static_cast<ptrdiff_t>(s.stride) * s.in_c;
  for (int ky = ky0; ky < ky1; ++ky) {
    const int iy = oy * s.stride + ky - s.pad;
    for (int kx = 0; kx < s.kernel; ++kx) {
      // Pixel p reads column ix0 + p * stride; valid p form one range.
      const int ix0 = ox0 * s.stride + kx - s.pad;
      const ptrdiff_t off0 = (static_cast<ptrdiff_t>(iy) * s.in_w + ix0) * s.in_c;
      const float* wp = w + static_cast<ptrdiff_t>(ky * s.kernel + kx) * s.in_c * oc + c0;
      // The common case needs no division: all P columns inside the input.
      if (ix0 >= 0 && ix0 + (P - 1) * s.stride < s.in_w) {
        const float* ip = in + off0;
        for (int ci = 0; ci < s.in_c; ++ci) {
          R wv[NB];
          for (int nb = 0; nb < NB; ++nb) wv[nb] = V::loadu(wp + nb * V::kLanes);
          for (int p = 0; p < P; ++p) {
            const R x = V::set1(ip[p * pix_step + ci]);
            for (int nb = 0; nb < NB; ++nb) {
              acc[p][nb] = V::add(acc[p][nb], V::mul(x, wv[nb]));
            }
          }
          wp += oc;
        }
      } else {
        const int p_lo = ix0 >= 0 ? 0 : (-ix0 + s.stride - 1) / s.stride;
        const int last = s.in_w - 1 - ix0;
        const int p_hi_raw = last >= 0 ? last / s.stride : -1;
        const int p_hi = p_hi_raw < P - 1 ? p_hi_raw : P - 1;
        if (p_lo > p_hi) continue;
        for (int ci = 0; ci < s.in_c; ++ci) {
          R wv[NB];
          for (int nb = 0; nb < NB; ++nb) wv[nb] = V::loadu(wp + nb * V::kLanes);
          for (int p = 0; p < P; ++p) {
            if (p < p_lo || p > p_hi) continue;  // padded tap: skipped
            const R x = V::set1(in[off0 + p * pix_step + ci]);
            for (int nb = 0; nb < NB; ++nb) {
              acc[p][nb] = V::add(acc[p][nb], V::mul(x, wv[nb]));
            }
          }
          wp += oc;
        }
      }
    }
  }
  store_tile<V, P, NB>(acc, act, out + (static_cast<ptrdiff_t>(oy) * s.out_w() + ox0) * oc + c0, oc);
}

// One channel block [c0, c0 + NB*W) over a whole output row, in tiles of P
// pixels and one shorter tile for the rest of the row.
template <class V, int P, int NB, int kC1Pixels = 6>
inline void conv_row_block(const Conv2dShape& s, const float* in,
                           const float* w, const float* bias, Act act,
                           float* out, int oy, int c0, int ky0, int ky1) {
  static_assert(P >= 1 && P <= 6, "remainder switch covers P <= 6");
  if (s.in_c == 1 && s.kernel == 3 && s.stride == 1) {
    conv_row_c1_s1<V, kC1Pixels, NB, 3>(s, in, w, bias, act, out, oy, c0, ky0, ky1);
    return;
  }
  const int ow = s.out_w();
  int ox = 0;
  // Short rows (deep layers: 8 or 4 columns) split better into 4s than into
  // P and a small remainder tile, whose few accumulators stall on latency.
  if (P > 4 && ow < 2 * P) {
    for (; ox + 4 <= ow; ox += 4) {
      conv_tile<V, 4, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
    }
  } else {
    // A remainder of 1 or 2 columns after the P-tiles (32 = 5 * 6 + 2) goes
    // with the last P-tile into 4-tiles (6 + 2 = 4 + 4, 6 + 1 = 4 + 3).
    const int r = ow % P;
    const bool fold = P > 4 && r > 0 && r < 3;
    const int end = fold ? ow - r - P : ow;
    for (; ox + P <= end; ox += P) {
      conv_tile<V, P, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
    }
    if (fold) {
      for (; ox + 4 <= ow; ox += 4) {
        conv_tile<V, 4, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1);
      }
    }
  }
  switch (ow - ox) {
    case 5: conv_tile<V, 5, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 4: conv_tile<V, 4, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 3: conv_tile<V, 3, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 2: conv_tile<V, 2, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    case 1: conv_tile<V, 1, NB>(s, in, w, bias, act, out, oy, ox, c0, ky0, ky1); break;
    default: break;
  }
}

template <class V, int P, int NB>
inline void conv2d_simd(const Conv2dShape& s, const float* in, const float* w,
                        const float* bias, Act act, float* out) {
  if (!conv2d_args_ok(s, in, w, out)) return;
  const int oh = s.out_h();
  const int ow = s.out_w();
  constexpr int kBig = NB * V::kLanes;
  const int big_end = s.out_c / kBig * kBig;
  const int vec_end = s.out_c / V::kLanes * V::kLanes;
  for (int oy = 0; oy < oh; ++oy) {
    const int base = oy * s.stride - s.pad;
    const int ky0 = base < 0 ? -base : 0;
    const int ky1 = base + s.kernel > s.in_h ? s.in_h - base : s.kernel;
    for (int c0 = 0; c0 < big_end; c0 += kBig) {
      conv_row_block<V, P, NB>(s, in, w, bias, act, out, oy, c0, ky0, ky1);
    }
    for (int c0 = big_end; c0 < vec_end; c0 += V::kLanes) {
      conv_row_block<V, P, 1>(s, in, w, bias, act, out, oy, c0, ky0, ky1);
    }
    if (vec_end < s.out_c) {
      for (int ox = 0; ox < ow; ++ox) {
        float* op = out + (static_cast<ptrdiff_t>(oy) * ow + ox) * s.out_c;
        for (int co = vec_end; co < s.out_c; ++co) {
          op[co] = conv_one(s, in, w, bias, act, oy, ox, co);
        }
      }
    }
  }
}

template <class V, int NB>
inline void fc_block(int in, int out, const float* x, const float* w,
                     const float* b, Act act, float* y, int o0) {
  using R = typename V::reg;
  R acc[NB];
  for (int nb = 0; nb < NB; ++nb) {
    acc[nb] = b != nullptr ? V::loadu(b + o0 + nb * V::kLanes) : V::zero();
  }
  const float* wp = w + o0;
  for (int i = 0; i < in; ++i) {
    const R xv = V::set1(x[i]);
    for (int nb = 0; nb < NB; ++nb) {
      acc[nb] = V::add(acc[nb], V::mul(xv, V::loadu(wp + nb * V::kLanes)));
    }
    wp += out;
  }
  for (int nb = 0; nb < NB; ++nb) {
    R r = acc[nb];
    if (act == Act::kRelu) r = V::relu(r);
    V::storeu(y + o0 + nb * V::kLanes, r);
  }
}

template <class V, int NB>
inline void fc_simd(int in, int out, const float* x, const float* w,
                    const float* b, Act act, float* y) {
  if (!fc_args_ok(in, out, x, w, y)) return;
  constexpr int kBig = NB * V::kLanes;
  const int big_end = out / kBig * kBig;
  const int vec_end = out / V::kLanes * V::kLanes;
  for (int o = 0; o < big_end; o += kBig) fc_block<V, NB>(in, out, x, w, b, act, y, o);
  for (int o = big_end; o < vec_end; o += V::kLanes) fc_block<V, 1>(in, out, x, w, b, act, y, o);
  for (int o = vec_end; o < out; ++o) {
    float acc = b != nullptr ? b[o] : 0.0f;
    for (int i = 0; i < in; ++i) {
      acc = acc + x[i] * w[static_cast<ptrdiff_t>(i) * out + o];
    }
    y[o] = act == Act::kRelu ? (acc > 0.0f ? acc : 0.0f) : acc;
  }
}

}  // namespace
}  // namespace hbeo::kernels
