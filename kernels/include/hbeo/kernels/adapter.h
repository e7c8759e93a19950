// Input adapter: a segmented depth image of any size (up to the bound) and
// its camera -> the network's fixed square crop. Removes unknown translation
// and scale. The training pipeline calls this very function on its rendered
// views, so train and runtime inputs agree.
//
// Rule (shared with raycast_ortho_fitted): take the mask's pixel bounding box
// [x0, x1] x [y0, y1] (inclusive), w = x1 - x0 + 1, h = y1 - y0 + 1; square
// side S = max(w, h) * (1 + 2 * margin) pixels, centred at
// ((x0 + x1 + 1) / 2, (y0 + y1 + 1) / 2) in pixel-edge coordinates. Crop pixel
// (u, v) takes the source pixel containing
// centre + ((u + 0.5) / crop - 0.5, (v + 0.5) / crop - 0.5) * S
// (nearest neighbour; outside the image counts as background).
// Crop value: masked pixel -> (d - d_min) / W_metric, where d_min is the least
// masked depth and W_metric the crop's metric width (S / fx * d_mean for a
// pinhole camera, S / fx for an orthographic one, fx in pixels per metre);
// background -> params.background.
// Millimetre depth is converted as mm * 0.001f, so a uint16 image and the
// same values in metres give identical bits. d_mean is summed in double in
// row-major order (the same bits on every build). ray_R is Rodrigues' formula
// for the axis z x n written out without trig: R = I + [v]x + [v]x^2/(1+n_z).
// params: crop in 1..kAdapterMaxCrop, margin in [0, 16], min_bbox >= 1.
#pragma once
#include <cstdint>

#include "hbeo/kernels/status.h"

namespace hbeo::kernels {

constexpr int kAdapterMaxWidth = 1280;
constexpr int kAdapterMaxHeight = 1024;
constexpr int kAdapterMaxCrop = 128;

struct Camera {
  float fx, fy, cx, cy;  // pixels; for orthographic: pixels per metre, cx/cy ignored
  int orthographic;      // 0: pinhole, 1: orthographic
};

// Exactly one of depth_m / depth_mm is non-null. Row-major, stride = width.
// mask != 0 marks the object. depth_mm == 0 inside the mask is bad depth.
struct DepthImage {
  int width = 0, height = 0;
  const float* depth_m = nullptr;
  const uint16_t* depth_mm = nullptr;
  const uint8_t* mask = nullptr;
};

struct AdapterParams {
  int crop = 64;
  float margin = 0.1f;
  float background = -1.0f;
  int min_bbox = 2;  // bounding box must be at least this wide and tall
  // rectify_view only: a point's footprint on the crop, in its pixel's
  // footprints (1..4; above 1 the footprints overlap and close the gaps a
  // slanted surface opens between neighbours).
  float splat = 1.25f;
  // rectify_view only: points per crop pixel along each axis (1..64) that a
  // large view is sampled at (every s-th pixel of every s-th row, s =
  // max(1, floor(side_px / (crop * density)))).
  float density = 2.0f;
};

struct AdapterInfo {
  int bbox[4];           // x0, y0, x1, y1 (inclusive)
  float center_px[2];    // crop centre, pixel-edge coordinates
  float side_px;         // S
  float d_min, d_mean;   // metres
  float metric_width;    // W_metric, metres
  // Rotation from the virtual camera that looks through the crop centre to
  // the real camera (minimal rotation taking +Z to the centre ray; identity
  // for orthographic). Pose in the real camera = ray_R * pose in the crop.
  float ray_R[9];
  int mask_pixels;
};

// crop_depth: crop*crop floats; crop_mask: crop*crop bytes (0/1).
// Errors: kInvalidArgument, kSizeTooLarge (image or crop), kEmptyMask,
// kMaskTooSmall, kBadDepth (NaN/Inf/<=0 inside the mask).
Status adapt_view(const DepthImage& img, const Camera& cam,
                  const AdapterParams& params, float* crop_depth,
                  uint8_t* crop_mask, AdapterInfo* info);

// Orthographic rectification of a pinhole view, for the network: the crop a
// camera looking along the crop centre's ray (info.ray_R, from adapt_view on
// the same image) would see orthographically. Each object pixel (x, y) with
// depth d is the point q = ray_R^T d ((x + 0.5 - cx) / fx, (y + 0.5 - cy) /
// fy, 1). A view whose crop would take more than params.density source pixels
// per crop pixel is sampled: every s-th pixel of every s-th row from the
// box's corner, s = max(1, floor(info.side_px / (crop * density))), each
// point standing for its s x s block. The crop is square, centred on the
// points' box in (q_x, q_y), each point widened by half its block's footprint
// (s d / fx, s d / fy); its side W is the box's longer side times (1 + 2
// margin), as adapt_view's. A point covers the crop pixels whose centres lie
// in its footprint times params.splat (at least the pixel it falls in); the
// least q_z wins. A background pixel between two
// covered ones (left and right, or above and below) takes the nearer one's
// depth. Crop value: (q_z - min q_z) / W, background -> params.background.
// Pinhole cameras only (kInvalidArgument otherwise); errors as adapt_view's.
struct RectifyInfo {
  float center_m[2];   // crop centre in the ray frame, metres
  float metric_width;  // W, metres
  float z_min;         // least q_z, metres
  int crop_pixels;     // object pixels in the crop
  int gaps_filled;     // of which filled between footprints
  int stride;          // s
};
Status rectify_view(const DepthImage& img, const Camera& cam, const AdapterParams& params,
                    const AdapterInfo& info, float* crop_depth, uint8_t* crop_mask,
                    RectifyInfo* out);

// Reverses the columns of a row-major w x h image in place: the crop of the
// view mirrored about the crop's centre column (so3_mirror_lateral gives the
// pose it shows).
void mirror_columns_f32(float* img, int w, int h);

}  // namespace hbeo::kernels
