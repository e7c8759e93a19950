// Network kernels of the bit-exact path: f32, no FMA contraction, fixed
// accumulation order. Activations are NHWC (channels last).
//
// Order contract (every variant): out = act(bias + sum over taps), taps added
// one at a time as acc = acc + (in * w) in the order ky, kx, ci (conv) or i
// (fully connected), starting from acc = bias; padded taps are skipped.
// SIMD variants vectorise over output channels, never over the sum.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/status.h"

namespace hbeo::kernels {

enum class Act : uint8_t { kNone = 0, kRelu = 1 };

struct Conv2dShape {
  int in_h, in_w, in_c;
  int out_c;
  int kernel;  // square kernel edge
  int stride;  // 1 or 2 (any >= 1 works in the reference)
  int pad;     // symmetric zero padding
  int out_h() const { return (in_h + 2 * pad - kernel) / stride + 1; }
  int out_w() const { return (in_w + 2 * pad - kernel) / stride + 1; }
};

// Weights HWIO: w[((ky * kernel + kx) * in_c + ci) * out_c + co]; bias[out_c].
void conv2d_f32(const Conv2dShape& s, const float* in, const float* w,
                const float* bias, Act act, float* out);
void conv2d_f32_ref(const Conv2dShape& s, const float* in, const float* w,
                    const float* bias, Act act, float* out);
void conv2d_f32__sse2(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);
void conv2d_f32__avx2(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);
void conv2d_f32__neon(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);

// Fully connected, weights transposed: w[i * out + o].
// y[o] = act(b[o] + sum_i x[i] * w[i * out + o]), i ascending.
void fc_f32(int in, int out, const float* x, const float* w, const float* b,
            Act act, float* y);
void fc_f32_ref(int in, int out, const float* x, const float* w,
                const float* b, Act act, float* y);
void fc_f32__sse2(int, int, const float*, const float*, const float*, Act,
                  float*);
void fc_f32__avx2(int, int, const float*, const float*, const float*, Act,
                  float*);
void fc_f32__neon(int, int, const float*, const float*, const float*, Act,
                  float*);

void relu_f32(int n, float* x);
// ELU: x > 0 ? x : alpha * (exp(x) - 1), detmath exp.
void elu_f32(int n, float alpha, float* x);
// 2x2 max pooling, stride 2, NHWC; odd trailing row/column dropped.
void maxpool2x2_f32(int h, int w, int c, const float* in, float* out);
// Mean over h*w per channel, summed in raster order, then divided.
void global_avgpool_f32(int h, int w, int c, const float* in, float* out);
// Max-subtracted softmax with detmath exp; sum in index order.
void softmax_f32(int n, const float* logits, float* out);

// Repacking helpers for tools (codegen, tests): OIHW (libtorch) -> HWIO, and
// [out][in] -> [in][out].
void pack_conv_oihw_to_hwio(int out_c, int in_c, int k, const float* oihw,
                            float* hwio);
void pack_fc_oi_to_io(int out, int in, const float* oi, float* io);

}  // namespace hbeo::kernels
