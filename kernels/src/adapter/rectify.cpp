// Orthographic rectification of a pinhole view (adapter.h, rectify_view):
// every object pixel back-projected with its metric depth, rotated into the
// frame of the ray through the crop centre and splatted orthographically
// into the crop with a depth test. Two passes over the mask's bounding box;
// no allocation, no libm.
#include <cstring>

#include "hbeo/kernels/adapter.h"

namespace hbeo::kernels {
namespace {

inline bool finitef(float x) { return x - x == 0.0f; }

inline int floor_i(float x) {  // |x| < 2^31 only
  int i = static_cast<int>(x);
  return (static_cast<float>(i) > x) ? i - 1 : i;
}

inline float depth_at(const DepthImage& img, int i) {
  if (img.depth_m) {
    const float d = img.depth_m[i];
    return (finitef(d) && d > 0.0f) ? d : -1.0f;
  }
  const uint16_t mm = img.depth_mm[i];
  return mm ? static_cast<float>(mm) * 0.001f : -1.0f;
}

// The point of pixel (x, y) at depth d in the ray frame: q = R^T p with
// p = d ((x + 0.5 - cx) / fx, (y + 0.5 - cy) / fy, 1). The same expression in
// both passes, so both see the same bits.
inline void ray_point(const Camera& cam, const float R[9], int x, int y, float d, float q[3]) {
  const float p0 = (static_cast<float>(x) + 0.5f - cam.cx) / cam.fx * d;
  const float p1 = (static_cast<float>(y) + 0.5f - cam.cy) / cam.fy * d;
  q[0] = R[0] * p0 + R[3] * p1 + R[6] * d;
  q[1] = R[1] * p0 + R[4] * p1 + R[7] * d;
  q[2] = R[2] * p0 + R[5] * p1 + R[8] * d;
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
      !(params.splat <= 4.0f))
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
  const float* R = info.ray_R;

  // Pass 1: the extent of the points, each widened by half its pixel's
  // footprint (d / fx by d / fy metres), as a pixel's box is its whole pixel.
  float lo[2] = {0.0f, 0.0f}, hi[2] = {0.0f, 0.0f}, z_min = 0.0f;
  int count = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const int i = y * W + x;
      if (!img.mask[i]) continue;
      const float d = depth_at(img, i);
      if (!(d > 0.0f)) return Status::kBadDepth;
      float q[3];
      ray_point(cam, R, x, y, d, q);
      const float hx = 0.5f * d / cam.fx, hy = 0.5f * d / cam.fy;
      const float a0 = q[0] - hx, a1 = q[0] + hx, b0 = q[1] - hy, b1 = q[1] + hy;
      if (count == 0) {
        lo[0] = a0; hi[0] = a1; lo[1] = b0; hi[1] = b1; z_min = q[2];
      } else {
        if (a0 < lo[0]) lo[0] = a0;
        if (a1 > hi[0]) hi[0] = a1;
        if (b0 < lo[1]) lo[1] = b0;
        if (b1 > hi[1]) hi[1] = b1;
        if (q[2] < z_min) z_min = q[2];
      }
      ++count;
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
  // nearest point wins. Depths are raw ray-frame z until the end.
  std::memset(crop_mask, 0, static_cast<size_t>(n) * n);
  const float half = 0.5f * nf;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const int i = y * W + x;
      if (!img.mask[i]) continue;
      const float d = depth_at(img, i);
      float q[3];
      ray_point(cam, R, x, y, d, q);
      const float u = (q[0] - c0) * scale + half, v = (q[1] - c1) * scale + half;
      const float hu = 0.5f * params.splat * d / cam.fx * scale;
      const float hv = 0.5f * params.splat * d / cam.fy * scale;
      if (!(u > -1.0f && u < nf + 1.0f && v > -1.0f && v < nf + 1.0f && hu < nf && hv < nf))
        continue;  // outside the crop (margin 0 edges) or a degenerate footprint
      int u0 = -floor_i(-(u - hu - 0.5f)), u1 = floor_i(u + hu - 0.5f);
      int v0 = -floor_i(-(v - hv - 0.5f)), v1 = floor_i(v + hv - 0.5f);
      if (u0 > u1) u0 = u1 = floor_i(u);
      if (v0 > v1) v0 = v1 = floor_i(v);
      if (u0 < 0) u0 = 0;
      if (v0 < 0) v0 = 0;
      if (u1 > n - 1) u1 = n - 1;
      if (v1 > n - 1) v1 = n - 1;
      for (int b = v0; b <= v1; ++b)
        for (int a = u0; a <= u1; ++a) {
          const int o = b * n + a;
          if (!crop_mask[o] || q[2] < crop_depth[o]) {
            crop_mask[o] = 1;
            crop_depth[o] = q[2];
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
  return Status::kOk;
}

}  // namespace hbeo::kernels
