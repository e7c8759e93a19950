// Network kernels of the bit-exact path: f32, no FMA contraction, fixed
// accumulation order. Activations are NHWC (channels last).
//
// Order contract (every variant): out = act(bias + sum over taps), taps added
// one at a time as acc = acc + (in * w) in the order ky, kx, ci (conv) or i
// (fully connected), starting from acc = bias; padded taps are skipped.
// SIMD variants vectorise over output channels, never over the sum.
// ReLU is (acc > 0 ? acc : 0) in every variant: NaN and -0 both become +0.
//
// Bad arguments (null pointers, sizes outside the bounds below, an empty
// output) make every variant return without writing anything; callers that
// need the reason call the *_validate functions, which return a Status.
// Buffers never alias: in/out, x/y must not overlap.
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

// Bounds: 1 <= in_h, in_w, in_c, out_c <= kNnMaxDim; 1 <= kernel <= 31;
// 1 <= stride <= 16; 0 <= pad < kernel; in_h + 2 pad >= kernel (same for w);
// every tensor (input, output, weights) below kNnMaxElems elements.
constexpr int kNnMaxDim = 1 << 16;
constexpr int64_t kNnMaxElems = (int64_t{1} << 31) - 1;
Status conv2d_f32_validate(const Conv2dShape& s);
// 1 <= in, out <= kNnMaxDim and in * out < kNnMaxElems.
Status fc_f32_validate(int in, int out);

// Weights HWIO: w[((ky * kernel + kx) * in_c + ci) * out_c + co]; bias[out_c]
// (bias may be null: the sum then starts from +0). The dispatching
// conv2d_f32 picks the variant of isa_active(); all give the same bits.
// The named variants (tests, benchmarks) are declared only on the
// architecture whose library has them.
void conv2d_f32(const Conv2dShape& s, const float* in, const float* w,
                const float* bias, Act act, float* out);
void conv2d_f32_ref(const Conv2dShape& s, const float* in, const float* w,
                    const float* bias, Act act, float* out);
#if defined(HBEO_ARCH_X86)
void conv2d_f32__sse2(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);
void conv2d_f32__avx2(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);
void conv2d_f32__avx512(const Conv2dShape&, const float*, const float*,
                        const float*, Act, float*);
#endif
#if defined(HBEO_ARCH_ARM)
void conv2d_f32__neon(const Conv2dShape&, const float*, const float*,
                      const float*, Act, float*);
#endif

// Fully connected, weights transposed: w[i * out + o]; b may be null.
// y[o] = act(b[o] + sum_i x[i] * w[i * out + o]), i ascending.
void fc_f32(int in, int out, const float* x, const float* w, const float* b,
            Act act, float* y);
void fc_f32_ref(int in, int out, const float* x, const float* w,
                const float* b, Act act, float* y);
#if defined(HBEO_ARCH_X86)
void fc_f32__sse2(int, int, const float*, const float*, const float*, Act,
                  float*);
void fc_f32__avx2(int, int, const float*, const float*, const float*, Act,
                  float*);
#endif
#if defined(HBEO_ARCH_ARM)
void fc_f32__neon(int, int, const float*, const float*, const float*, Act,
                  float*);
#endif

// In place, elementwise; n <= 0 or null does nothing. ReLU as above.
void relu_f32(int n, float* x);
// ELU: x > 0 ? x : alpha * (exp(x) - 1), detmath exp (the translated ELU of
// the MDN variances adds 1 + eps on top, DESIGN.md).
void elu_f32(int n, float alpha, float* x);
// 2x2 max pooling, stride 2, NHWC; odd trailing row/column dropped. Taps
// compared in the order (0,0), (0,1), (1,0), (1,1) with m = v > m ? v : m.
void maxpool2x2_f32(int h, int w, int c, const float* in, float* out);
// Mean over h*w per channel, summed in raster order from +0, then divided
// by float(h * w).
void global_avgpool_f32(int h, int w, int c, const float* in, float* out);
// Max-subtracted softmax with detmath exp; sum in index order; out = e / sum.
// logits and out may be the same buffer.
void softmax_f32(int n, const float* logits, float* out);

// Repacking helpers for tools (codegen, tests): OIHW (libtorch) -> HWIO, and
// [out][in] -> [in][out].
void pack_conv_oihw_to_hwio(int out_c, int in_c, int k, const float* oihw,
                            float* hwio);
void pack_fc_oi_to_io(int out, int in, const float* oi, float* io);

}  // namespace hbeo::kernels
