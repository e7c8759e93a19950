// Reference network kernels (the golden, bit-exact path). Deliberately
// plain: the SIMD variants in nn__<isa>.cpp must reproduce these loops bit
// for bit; conv2d_f32 / fc_f32 pick one in ../dispatch.cpp.
#include "hbeo/kernels/nn.h"

#include "hbeo/kernels/detmath.h"
#include "nn_check.h"

namespace hbeo::kernels {
namespace {

inline float relu1(float v) { return v > 0.0f ? v : 0.0f; }

bool dim_ok(int v) { return v >= 1 && v <= kNnMaxDim; }

}  // namespace

Status conv2d_f32_validate(const Conv2dShape& s) {
  if (!dim_ok(s.in_h) || !dim_ok(s.in_w) || !dim_ok(s.in_c) ||
      !dim_ok(s.out_c)) {
    return Status::kInvalidArgument;
  }
  if (s.kernel < 1 || s.kernel > 31 || s.stride < 1 || s.stride > 16 ||
      s.pad < 0 || s.pad >= s.kernel) {
    return Status::kInvalidArgument;
  }
  // (in + 2 pad - k) / stride truncates towards zero: negative would give 1.
  if (s.in_h + 2 * s.pad < s.kernel || s.in_w + 2 * s.pad < s.kernel) {
    return Status::kInvalidArgument;
  }
  const int64_t in_elems = int64_t{s.in_h} * s.in_w * s.in_c;
  const int64_t out_elems = int64_t{s.out_h()} * s.out_w() * s.out_c;
  const int64_t w_elems = int64_t{s.kernel} * s.kernel * s.in_c * s.out_c;
  if (in_elems > kNnMaxElems || out_elems > kNnMaxElems ||
      w_elems > kNnMaxElems) {
    return Status::kSizeTooLarge;
  }
  return Status::kOk;
}

Status fc_f32_validate(int in, int out) {
  if (!dim_ok(in) || !dim_ok(out)) return Status::kInvalidArgument;
  if (int64_t{in} * out > kNnMaxElems) return Status::kSizeTooLarge;
  return Status::kOk;
}

void conv2d_f32_ref(const Conv2dShape& s, const float* in, const float* w,
                    const float* bias, Act act, float* out) {
  if (!conv2d_args_ok(s, in, w, out)) return;
  const int oh = s.out_h();
  const int ow = s.out_w();
  for (int oy = 0; oy < oh; ++oy) {
    for (int ox = 0; ox < ow; ++ox) {
      float* op = out + (static_cast<ptrdiff_t>(oy) * ow + ox) * s.out_c;
      for (int co = 0; co < s.out_c; ++co) {
        float acc = bias != nullptr ? bias[co] : 0.0f;
        for (int ky = 0; ky < s.kernel; ++ky) {
          const int iy = oy * s.stride + ky - s.pad;
          if (iy < 0 || iy >= s.in_h) continue;  // padded taps are skipped
          for (int kx = 0; kx < s.kernel; ++kx) {
            const int ix = ox * s.stride + kx - s.pad;
            if (ix < 0 || ix >= s.in_w) continue;
            const float* ip =
                in + (static_cast<ptrdiff_t>(iy) * s.in_w + ix) * s.in_c;
            const float* wp =
                w + static_cast<ptrdiff_t>(ky * s.kernel + kx) * s.in_c * s.out_c + co;
            for (int ci = 0; ci < s.in_c; ++ci) {
              acc = acc + ip[ci] * wp[static_cast<ptrdiff_t>(ci) * s.out_c];
            }
          }
        }
        op[co] = act == Act::kRelu ? relu1(acc) : acc;
      }
    }
  }
}

void fc_f32_ref(int in, int out, const float* x, const float* w,
                const float* b, Act act, float* y) {
  if (!fc_args_ok(in, out, x, w, y)) return;
  for (int o = 0; o < out; ++o) {
    float acc = b != nullptr ? b[o] : 0.0f;
    for (int i = 0; i < in; ++i) {
      acc = acc + x[i] * w[static_cast<ptrdiff_t>(i) * out + o];
    }
    y[o] = act == Act::kRelu ? relu1(acc) : acc;
  }
}

void relu_f32(int n, float* x) {
  if (x == nullptr) return;
  for (int i = 0; i < n; ++i) x[i] = relu1(x[i]);
}

void elu_f32(int n, float alpha, float* x) {
  if (x == nullptr) return;
  for (int i = 0; i < n; ++i) {
    const float v = x[i];
    x[i] = v > 0.0f ? v : alpha * (exp_f32(v) - 1.0f);
  }
}

void maxpool2x2_f32(int h, int w, int c, const float* in, float* out) {
  if (in == nullptr || out == nullptr || h < 2 || w < 2 || c < 1) return;
  if (int64_t{h} * w * c > kNnMaxElems) return;
  const int oh = h / 2;
  const int ow = w / 2;
  for (int oy = 0; oy < oh; ++oy) {
    for (int ox = 0; ox < ow; ++ox) {
      const float* p00 = in + (static_cast<ptrdiff_t>(2 * oy) * w + 2 * ox) * c;
      const float* p01 = p00 + c;
      const float* p10 = p00 + static_cast<ptrdiff_t>(w) * c;
      const float* p11 = p10 + c;
      float* op = out + (static_cast<ptrdiff_t>(oy) * ow + ox) * c;
      for (int ch = 0; ch < c; ++ch) {
        float m = p00[ch];
        m = p01[ch] > m ? p01[ch] : m;
        m = p10[ch] > m ? p10[ch] : m;
        m = p11[ch] > m ? p11[ch] : m;
        op[ch] = m;
      }
    }
  }
}

void global_avgpool_f32(int h, int w, int c, const float* in, float* out) {
  if (in == nullptr || out == nullptr || h < 1 || w < 1 || c < 1) return;
  if (int64_t{h} * w * c > kNnMaxElems || int64_t{h} * w > (1 << 24)) return;
  const int n = h * w;
  const float fn = static_cast<float>(n);  // exact: n <= 2^24
  for (int ch = 0; ch < c; ++ch) {
    float acc = 0.0f;
    for (int p = 0; p < n; ++p) acc = acc + in[static_cast<ptrdiff_t>(p) * c + ch];
    out[ch] = acc / fn;
  }
}

void softmax_f32(int n, const float* logits, float* out) {
  if (logits == nullptr || out == nullptr || n < 1) return;
  float m = logits[0];
  for (int i = 1; i < n; ++i) m = logits[i] > m ? logits[i] : m;
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) {
    const float e = exp_f32(logits[i] - m);
    out[i] = e;
    sum = sum + e;
  }
  for (int i = 0; i < n; ++i) out[i] = out[i] / sum;
}

void pack_conv_oihw_to_hwio(int out_c, int in_c, int k, const float* oihw,
                            float* hwio) {
  if (oihw == nullptr || hwio == nullptr || out_c < 1 || in_c < 1 || k < 1) return;
  if (int64_t{out_c} * in_c * k * k > kNnMaxElems) return;
  for (int co = 0; co < out_c; ++co) {
    for (int ci = 0; ci < in_c; ++ci) {
      for (int ky = 0; ky < k; ++ky) {
        for (int kx = 0; kx < k; ++kx) {
          const ptrdiff_t src = ((static_cast<ptrdiff_t>(co) * in_c + ci) * k + ky) * k + kx;
          const ptrdiff_t dst = ((static_cast<ptrdiff_t>(ky) * k + kx) * in_c + ci) * out_c + co;
          hwio[dst] = oihw[src];
        }
      }
    }
  }
}

void pack_fc_oi_to_io(int out, int in, const float* oi, float* io) {
  if (oi == nullptr || io == nullptr || out < 1 || in < 1) return;
  if (int64_t{out} * in > kNnMaxElems) return;
  for (int o = 0; o < out; ++o) {
    for (int i = 0; i < in; ++i) {
      io[static_cast<ptrdiff_t>(i) * out + o] = oi[static_cast<ptrdiff_t>(o) * in + i];
    }
  }
}

}  // namespace hbeo::kernels
