// Orthographic rectification of a pinhole view (adapter.h, rectify_view):
// every object pixel back-projected with its metric depth, rotated into the
// frame of the ray through the crop centre and splatted orthographically
// into the crop with a depth test. Two passes over the mask's bounding box;
// no allocation, no libm.
#include <cstring>

#include "hbeo/kernels/adapter.h"
#include "adapter_internal.h"

namespace hbeo::kernels {
namespace {

using adapter_detail::depth_at;
using adapter_detail::finitef;
using adapter_detail::floor_i;

// The ray frame's direction of pixel (x, y): q = d * dir, dir = R^T ((x + 0.5
// - cx) / fx, (y + 0.5 - cy) / fy, 1), with the divisions as products by the
// reciprocals and the row's part of R^T's product taken once per row. Both
// passes evaluate the same expressions, so they see the same bits.
struct RayRow {
  float c[3];  // R[3 + k] * b + R[6 + k], b = (y + 0.5 - cy) / fy
};

inline RayRow ray_row(const float R[9], float b) {
  RayRow r;
  for (int k = 0; k < 3; ++k) r.c[k] = R[3 + k] * b + R[6 + k];
  return r;
}

inline void ray_point(const float R[9], const RayRow& row, float a, float d, float q[3]) {
  q[0] = (R[0] * a + row.c[0]) * d;
  q[1] = (R[1] * a + row.c[1]) * d;
  q[2] = (R[2] * a + row.c[2]) * d;
}

// Next object pixel of row m at or after x in steps of st (past x1: none);
// with st = 1, 8 empty mask bytes are skipped at a time.
inline int next_object(const uint8_t* m, int x, int x1, int st) {
  while (x <= x1) {
    if (st == 1 && x + 8 <= x1 + 1) {
      uint64_t word;
      std::memcpy(&word, m + x, 8);
      if (!word) {
        x += 8;
        continue;
      }
    }
    if (m[x]) return x;
    x += st;
  }
  return x;
}

}  // namespace

Status rectify_view(const DepthImage& img, const Camera& cam, const AdapterParams& params,
                    const AdapterInfo& info, float* crop_depth, uint8_t* crop_mask,
                    RectifyInfo* out) {
  if (!crop_depth || !crop_mask || !out || !img.mask) return Status::kInvalidArgument;
  if ((img.depth_m == nullptr) == (img.depth_mm == nullptr)) return Status::kInvalidArgument;
  if (cam.orthographic != 0 || !finitef(cam.fx) || !(cam.fx > 0.0f) || !finitef(cam.fy) ||
      !(cam.fy > 0.0f) || !finitef(cam.cx) || !finitef(cam.cy))
    return Status::kInvalidArgument;
  if (params.crop <= 0 || !finitef(params.margin) || params.margin < 0.0f ||
      params.margin > 16.0f || !finitef(params.background) || !(params.splat >= 1.0f) ||
      !(params.splat <= 4.0f) || !(params.density >= 1.0f) || !(params.density <= 64.0f))
    return Status::kInvalidArgument;
  if (img.width <= 0 || img.height <= 0) return Status::kInvalidArgument;
  if (img.width > kAdapterMaxWidth || img.height > kAdapterMaxHeight ||
      params.crop > kAdapterMaxCrop)
    return Status::kSizeTooLarge;
  const int W = img.width;
  const int x0 = info.bbox[0], y0 = info.bbox[1], x1 = info.bbox[2], y1 = info.bbox[3];
  if (x0 < 0 || y0 < 0 || x1 >= W || y1 >= img.height || x0 > x1 || y0 > y1)
    return Status::kInvalidArgument;
  for (int k = 0; k < 9; ++k)
    if (!finitef(info.ray_R[k])) return Status::kInvalidArgument;
  if (!finitef(info.side_px) || !(info.side_px > 0.0f)) return Status::kInvalidArgument;
  const float* R = info.ray_R;

  // Every s-th pixel of every s-th row, from the box's corner: a large view
  // is sampled at params.density points per crop pixel (at the adapter's
  // scale, the mean depth), each standing for its s x s block of pixels.
  int st = static_cast<int>(info.side_px / (static_cast<float>(params.crop) * params.density));
  if (!(st >= 1)) st = 1;
  if (st > 64) st = 64;
  const float sf = static_cast<float>(st);
  // Pass 1: the extent of the points, each widened by half its block's
  // footprint (s d / fx by s d / fy metres), as a pixel's box is its whole
  // pixel.
  const float ifx = 1.0f / cam.fx, ify = 1.0f / cam.fy;
  const float hfx = 0.5f * sf * ifx, hfy = 0.5f * sf * ify;
  constexpr float kInf = __builtin_huge_valf();
  float lo[2] = {kInf, kInf}, hi[2] = {-kInf, -kInf}, z_min = kInf;
  int count = 0;
  for (int y = y0; y <= y1; y += st) {
    const uint8_t* m = img.mask + static_cast<long>(y) * W;
    const RayRow row = ray_row(R, (static_cast<float>(y) + 0.5f - cam.cy) * ify);
    for (int x = next_object(m, x0, x1, st); x <= x1; x = next_object(m, x + st, x1, st)) {
      const float d = depth_at(img, y * W + x);
      if (!(d > 0.0f)) return Status::kBadDepth;
      float q[3];
      ray_point(R, row, (static_cast<float>(x) + 0.5f - cam.cx) * ifx, d, q);
      const float hx = d * hfx, hy = d * hfy;
      const float a0 = q[0] - hx, a1 = q[0] + hx, b0 = q[1] - hy, b1 = q[1] + hy;
      lo[0] = a0 < lo[0] ? a0 : lo[0];
      hi[0] = a1 > hi[0] ? a1 : hi[0];
      lo[1] = b0 < lo[1] ? b0 : lo[1];
      hi[1] = b1 > hi[1] ? b1 : hi[1];
      z_min = q[2] < z_min ? q[2] : z_min;
      ++count;
    }
  }
  if (count == 0) return Status::kEmptyMask;
  const float ex = hi[0] - lo[0], ey = hi[1] - lo[1];
  const float S = (ex > ey ? ex : ey) * (1.0f + 2.0f * params.margin);
  const int n = params.crop;
  const float nf = static_cast<float>(n);
  const float scale = nf / S;  // crop pixels per metre
  const float c0 = 0.5f * (lo[0] + hi[0]), c1 = 0.5f * (lo[1] + hi[1]);
  if (!finitef(S) || !(S > 0.0f) || !finitef(scale) || !finitef(c0) || !finitef(c1) ||
      !finitef(z_min))
    return Status::kInvalidArgument;

  // Pass 2: each point covers the crop pixels whose centres lie in its
  // footprint (times params.splat), at least the pixel it falls in; the
  // nearest point wins. Depths are raw ray-frame z until the end, starting
  // at +Inf, so the depth test is a minimum (no branch on the mask, whose
  // bytes only say "covered").
  std::memset(crop_mask, 0, static_cast<size_t>(n) * n);
  for (int o = 0; o < n * n; ++o) crop_depth[o] = kInf;
  const float half = 0.5f * nf;
  const float ku = 0.5f * params.splat * sf * ifx * scale, kv = 0.5f * params.splat * sf * ify * scale;
  for (int y = y0; y <= y1; y += st) {
    const uint8_t* m = img.mask + static_cast<long>(y) * W;
    const RayRow row = ray_row(R, (static_cast<float>(y) + 0.5f - cam.cy) * ify);
    for (int x = next_object(m, x0, x1, st); x <= x1; x = next_object(m, x + st, x1, st)) {
      const float d = depth_at(img, y * W + x);
      float q[3];
      ray_point(R, row, (static_cast<float>(x) + 0.5f - cam.cx) * ifx, d, q);
      const float u = (q[0] - c0) * scale + half, v = (q[1] - c1) * scale + half;
      const float hu = d * ku, hv = d * kv;
      if (!(u > -1.0f && u < nf + 1.0f && v > -1.0f && v < nf + 1.0f && hu < nf && hv < nf))
        continue;  // outside the crop (margin 0 edges) or a degenerate footprint
      // The pixel the point falls in, widened to the pixels whose centres lie
      // in [u - hu, u + hu] when the footprint reaches past half a pixel (the
      // pixel it falls in is among them then; below, that centre is the only
      // one the range can hold). Per axis; dense views never widen.
      int u0 = floor_i(u), u1 = u0, v0 = floor_i(v), v1 = v0;
      if (hu >= 0.5f) u0 = -floor_i(-(u - hu - 0.5f)), u1 = floor_i(u + hu - 0.5f);
      if (hv >= 0.5f) v0 = -floor_i(-(v - hv - 0.5f)), v1 = floor_i(v + hv - 0.5f);
      u0 = u0 < 0 ? 0 : u0;
      v0 = v0 < 0 ? 0 : v0;
      u1 = u1 > n - 1 ? n - 1 : u1;
      v1 = v1 > n - 1 ? n - 1 : v1;
      for (int b = v0; b <= v1; ++b)
        for (int a = u0; a <= u1; ++a) {
          const int o = b * n + a;
          crop_depth[o] = q[2] < crop_depth[o] ? q[2] : crop_depth[o];
          crop_mask[o] = 1;
        }
    }
  }

  // A background pixel between two object pixels (left and right, or above
  // and below) is a gap between footprints: it takes the nearer of the pair.
  // Read from the splat alone (mask 1), written as 2, so the order of the
  // scan does not matter.
  int filled = 0;
  for (int b = 0; b < n; ++b)
    for (int a = 0; a < n; ++a) {
      const int o = b * n + a;
      if (crop_mask[o]) continue;
      float z = 0.0f;
      bool gap = false;
      if (a > 0 && a + 1 < n && crop_mask[o - 1] == 1 && crop_mask[o + 1] == 1) {
        z = crop_depth[o - 1] < crop_depth[o + 1] ? crop_depth[o - 1] : crop_depth[o + 1];
        gap = true;
      }
      if (b > 0 && b + 1 < n && crop_mask[o - n] == 1 && crop_mask[o + n] == 1) {
        const float zv = crop_depth[o - n] < crop_depth[o + n] ? crop_depth[o - n] : crop_depth[o + n];
        if (!gap || zv < z) z = zv;
        gap = true;
      }
      if (gap) {
        crop_mask[o] = 2;
        crop_depth[o] = z;
        ++filled;
      }
    }

  const float inv_S = 1.0f / S;
  int pixels = 0;
  for (int o = 0; o < n * n; ++o) {
    if (crop_mask[o]) {
      crop_mask[o] = 1;
      crop_depth[o] = (crop_depth[o] - z_min) * inv_S;
      if (!finitef(crop_depth[o])) return Status::kInvalidArgument;
      ++pixels;
    } else {
      crop_depth[o] = params.background;
    }
  }
  if (pixels == 0) return Status::kEmptyMask;
  out->center_m[0] = c0;
  out->center_m[1] = c1;
  out->metric_width = S;
  out->z_min = z_min;
  out->crop_pixels = pixels;
  out->gaps_filled = filled;
  out->stride = st;
  return Status::kOk;
}

}  // namespace hbeo::kernels
