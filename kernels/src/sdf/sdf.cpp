// Reference EDT / SDF; sdf_f32_u8 and sdf_error_frobenius pick a variant in
// ../dispatch.cpp. The reference is the separable exact transform of
// Felzenszwalb & Huttenlocher ("Distance Transforms of Sampled Functions",
// 2012): a 1-D distance along each column, then the lower envelope of
// parabolas along each row, in exact integer arithmetic.
#include <cstring>

#include "hbeo/kernels/sdf.h"
#include "sdf_internal.h"

namespace hbeo::kernels {
namespace {

using sdf_detail::align_scratch;

// Row pass of FH on f[0..n): out[x] = min_i (x-i)^2 + f[i]. Intersections are
// compared by cross-multiplication, so no division and no rounding: with
// n <= 256 and f <= (2*256)^2 every product stays below 2^31.
void envelope_1d(const int32_t* f, int n, int32_t* out, int32_t* v, int32_t* big_f) {
  for (int q = 0; q < n; ++q) big_f[q] = f[q] + q * q;
  int k = 0;
  v[0] = 0;
  for (int q = 1; q < n; ++q) {
    // Pop v[k] while the parabola at q hides it: s(v[k],q) <= s(v[k-1],v[k]).
    while (k > 0) {
      const int32_t a = v[k - 1], b = v[k];
      if ((big_f[q] - big_f[b]) * (b - a) <= (big_f[b] - big_f[a]) * (q - b)) {
        --k;
      } else {
        break;
      }
    }
    v[++k] = q;
  }
  int j = 0;
  for (int x = 0; x < n; ++x) {
    // Advance while the boundary s(v[j], v[j+1]) lies left of x.
    while (j < k && big_f[v[j + 1]] - big_f[v[j]] < 2 * x * (v[j + 1] - v[j])) ++j;
    const int32_t d = x - v[j];
    out[x] = d * d + f[v[j]];
  }
}

// Squared EDT into out (w*h); rows is 3*kSdfMaxDim int32 of work space.
// Returns false (out untouched beyond the first pass) when no pixel is target.
bool edt_core(const uint8_t* mask, int w, int h, bool target, int32_t* out, int32_t* rows) {
  // Larger than any real distance (<= w-1, h-1), small enough that
  // (x-i)^2 + inf^2 fits int32: a column without target then never wins.
  const int32_t inf = w + h;
  bool any = false;
  for (int x = 0; x < w; ++x) {
    int32_t g = inf;
    for (int y = 0; y < h; ++y) {
      const bool t = (mask[y * w + x] != 0) == target;
      g = t ? 0 : (g + 1 < inf ? g + 1 : inf);
      any = any || t;
      out[y * w + x] = g;
    }
    g = inf;
    for (int y = h - 1; y >= 0; --y) {
      const int32_t up = g + 1 < inf ? g + 1 : inf;
      g = out[y * w + x] < up ? out[y * w + x] : up;
      out[y * w + x] = g * g;
    }
  }
  if (!any) return false;
  int32_t* f = rows;
  int32_t* v = rows + kSdfMaxDim;
  int32_t* big_f = rows + 2 * kSdfMaxDim;
  for (int y = 0; y < h; ++y) {
    std::memcpy(f, out + y * w, sizeof(int32_t) * std::size_t(w));
    envelope_1d(f, w, out + y * w, v, big_f);
  }
  return true;
}

}  // namespace

std::size_t sdf_scratch_bytes(int w, int h) {
  if (w <= 0 || h <= 0 || w > kSdfMaxDim || h > kSdfMaxDim) return 0;
  return sdf_detail::scratch_bytes(w, h);
}

Status edt_sq_u8(const uint8_t* mask, int w, int h, uint8_t target, int32_t* out_sq,
                 void* scratch, std::size_t scratch_len) {
  const Status st = sdf_detail::check_args(mask, w, h, out_sq, scratch, scratch_len);
  if (st != Status::kOk) return st;
  int32_t* rows = reinterpret_cast<int32_t*>(align_scratch(scratch));
  if (!edt_core(mask, w, h, target != 0, out_sq, rows)) {
    for (int i = 0; i < w * h; ++i) out_sq[i] = kEdtInfSq;
  }
  return Status::kOk;
}

Status sdf_f32_u8_ref(const uint8_t* mask, int w, int h, float* out, void* scratch,
                      std::size_t scratch_len) {
  Status st = sdf_detail::check_args(mask, w, h, out, scratch, scratch_len);
  if (st != Status::kOk) return st;
  st = sdf_detail::check_mask_sides(mask, w, h);
  if (st != Status::kOk) return st;
  uint8_t* base = align_scratch(scratch);
  const std::size_t plane = std::size_t(sdf_detail::padded_stride(w)) * std::size_t(h);
  int32_t* d_out = reinterpret_cast<int32_t*>(base);
  int32_t* d_in = d_out + plane;
  int32_t* rows = d_in + plane;
  edt_core(mask, w, h, true, d_out, rows);
  edt_core(mask, w, h, false, d_in, rows);
  for (int i = 0; i < w * h; ++i) {
    // Squared distances < 2^24 convert exactly; IEEE sqrt rounds identically
    // everywhere; one of the two terms is 0, so the difference is exact.
    out[i] = sdf_detail::sqrt_ieee(float(d_out[i])) - sdf_detail::sqrt_ieee(float(d_in[i]));
  }
  return Status::kOk;
}

namespace sdf_detail {

float error_frobenius_ref(const float* a, const float* b, int n) {
  if (a == nullptr || b == nullptr || n < 0) return kFrobeniusBadArg;
  float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const float d = a[i] - b[i];
    s[i & 7] = s[i & 7] + d * d;
  }
  return sdf_detail::sqrt_ieee(combine8(s));
}

}  // namespace sdf_detail

}  // namespace hbeo::kernels
