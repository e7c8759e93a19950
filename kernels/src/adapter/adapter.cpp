// Input adapter (adapter.h): mask bounding box -> square crop, nearest
// sampling, depth normalised by the crop's metric width. One pass to measure
// the mask, one pass over the crop; no allocation.
#include "hbeo/kernels/adapter.h"
#include "adapter_internal.h"

#include <algorithm>
#include <cstring>

namespace hbeo::kernels {
namespace {

using adapter_detail::depth_at;
using adapter_detail::finitef;
using adapter_detail::floor_i;

// Minimal rotation taking +Z to the unit vector n (Rodrigues with axis
// z x n, cos = n_z): R = I + [v]x + [v]x^2 / (1 + n_z). n_z > 0 here.
void rotation_z_to(const float n[3], float R[9]) {
  const float k = 1.0f / (1.0f + n[2]);
  R[0] = 1.0f - n[0] * n[0] * k;
  R[1] = -(n[0] * n[1] * k);
  R[2] = n[0];
  R[3] = R[1];
  R[4] = 1.0f - n[1] * n[1] * k;
  R[5] = n[1];
  R[6] = -n[0];
  R[7] = -n[1];
  R[8] = n[2];
}

}  // namespace

Status adapt_view(const DepthImage& img, const Camera& cam,
                  const AdapterParams& params, float* crop_depth,
                  uint8_t* crop_mask, AdapterInfo* info) {
  if (!crop_depth || !crop_mask || !info || !img.mask)
    return Status::kInvalidArgument;
  if ((img.depth_m == nullptr) == (img.depth_mm == nullptr))
    return Status::kInvalidArgument;  // exactly one depth source
  if (img.width <= 0 || img.height <= 0 || params.crop <= 0 ||
      params.min_bbox < 1 || !finitef(params.margin) || params.margin < 0.0f ||
      params.margin > 16.0f ||
      !finitef(params.background))
    return Status::kInvalidArgument;
  if (!finitef(cam.fx) || !(cam.fx > 0.0f) || !finitef(cam.fy) ||
      !(cam.fy > 0.0f) || !finitef(cam.cx) || !finitef(cam.cy) ||
      (cam.orthographic != 0 && cam.orthographic != 1))
    return Status::kInvalidArgument;
  if (img.width > kAdapterMaxWidth || img.height > kAdapterMaxHeight ||
      params.crop > kAdapterMaxCrop)
    return Status::kSizeTooLarge;

  const int W = img.width, H = img.height;
  int x0 = W, y0 = H, x1 = -1, y1 = -1, count = 0;
  float d_min = 0.0f;
  double d_sum = 0.0;  // fixed order, IEEE double: the same bits everywhere
  for (int y = 0; y < H; ++y) {
    const uint8_t* m = img.mask + static_cast<long>(y) * W;
    for (int x = 0; x < W; ++x) {
      // Background dominates: skip 8 empty mask bytes at a time.
      if ((x & 7) == 0 && x + 8 <= W) {
        uint64_t word;
        std::memcpy(&word, m + x, 8);
        if (!word) {
          x += 7;
          continue;
        }
      }
      if (!m[x]) continue;
      const float d = depth_at(img, y * W + x);
      if (!(d > 0.0f)) return Status::kBadDepth;
      if (count == 0 || d < d_min) d_min = d;
      d_sum += static_cast<double>(d);
      ++count;
      if (x < x0) x0 = x;
      if (x > x1) x1 = x;
      if (y < y0) y0 = y;
      if (y > y1) y1 = y;
    }
  }
  if (count == 0) return Status::kEmptyMask;
  const int bw = x1 - x0 + 1, bh = y1 - y0 + 1;
  if (bw < params.min_bbox || bh < params.min_bbox) return Status::kMaskTooSmall;

  const float S = static_cast<float>(bw > bh ? bw : bh) * (1.0f + 2.0f * params.margin);
  const float ccx = 0.5f * static_cast<float>(x0 + x1 + 1);
  const float ccy = 0.5f * static_cast<float>(y0 + y1 + 1);
  const float d_mean = static_cast<float>(d_sum / static_cast<double>(count));
  const float metric = cam.orthographic ? S / cam.fx : S / cam.fx * d_mean;
  const float inv_metric = 1.0f / metric;
  // A focal length or depth at the edge of float (fx of 1e-38 or 3e38 pixels
  // per metre, denormal depths) gives a metric width of 0 or Inf and a crop
  // of NaN: such a camera is rejected, as are normalised depths that
  // overflow below.
  if (!finitef(metric) || !(metric > 0.0f) || !finitef(inv_metric))
    return Status::kInvalidArgument;

  const int n = params.crop;
  const float nf = static_cast<float>(n);
  for (int v = 0; v < n; ++v) {
    const float sy = ccy + ((static_cast<float>(v) + 0.5f) / nf - 0.5f) * S;
    const int py = floor_i(sy);
    const bool row_in = sy >= 0.0f && py < H;
    for (int u = 0; u < n; ++u) {
      const float sx = ccx + ((static_cast<float>(u) + 0.5f) / nf - 0.5f) * S;
      const int px = floor_i(sx);
      const int o = v * n + u;
      crop_mask[o] = 0;
      crop_depth[o] = params.background;
      if (!row_in || sx < 0.0f || px >= W) continue;
      const int i = py * W + px;
      if (!img.mask[i]) continue;
      const float z = (depth_at(img, i) - d_min) * inv_metric;
      if (!finitef(z)) return Status::kInvalidArgument;
      crop_mask[o] = 1;
      crop_depth[o] = z;
    }
  }

  info->bbox[0] = x0; info->bbox[1] = y0; info->bbox[2] = x1; info->bbox[3] = y1;
  info->center_px[0] = ccx;
  info->center_px[1] = ccy;
  info->side_px = S;
  info->d_min = d_min;
  info->d_mean = d_mean;
  info->metric_width = metric;
  info->mask_pixels = count;
  if (cam.orthographic) {
    for (int k = 0; k < 9; ++k) info->ray_R[k] = (k % 4 == 0) ? 1.0f : 0.0f;
  } else {
    const float r[3] = {(ccx - cam.cx) / cam.fx, (ccy - cam.cy) / cam.fy, 1.0f};
    const float q = r[0] * r[0] + r[1] * r[1] + 1.0f;
    float nrm[3];
    if (finitef(q)) {
      const float inv = 1.0f / __builtin_sqrtf(q);
      nrm[0] = r[0] * inv;
      nrm[1] = r[1] * inv;
      nrm[2] = inv;
    } else {
      // A principal point far outside the image, or a tiny focal length: the
      // ray is all but perpendicular to the axis and its float square
      // overflows. Every finite input fits IEEE double here (at most
      // ~2.4e83, squared ~6e166).
      const double a = (static_cast<double>(ccx) - cam.cx) / cam.fx;
      const double b = (static_cast<double>(ccy) - cam.cy) / cam.fy;
      const double inv = 1.0 / __builtin_sqrt(a * a + b * b + 1.0);
      nrm[0] = static_cast<float>(a * inv);
      nrm[1] = static_cast<float>(b * inv);
      nrm[2] = static_cast<float>(inv);
    }
    rotation_z_to(nrm, info->ray_R);
  }
  return Status::kOk;
}

void mirror_columns_f32(float* img, int w, int h) {
  for (int y = 0; y < h; ++y) std::reverse(img + y * w, img + y * w + w);
}

}  // namespace hbeo::kernels
