// libFuzzer target: kernels::adapt_view on arbitrary images, masks, depths
// (NaN, Inf, huge, denormal, zero, negative), cameras (fx/fy <= 0, non-finite,
// principal point far outside, bad projection flag) and adapter parameters.
// The image and the crop buffers are allocated at exactly their sizes, so
// ASan reports any access past them. On kOk the output must follow adapter.h:
// bounding box inside the image and at least min_bbox, crop mask 0/1, masked
// crop depths finite and >= 0, background elsewhere, finite positive
// d_min/d_mean/metric width, ray_R a rotation. A pinhole view that adapts
// is then rectified (kernels::rectify_view, its own documented statuses); on
// kOk its crop follows the same rules and its counts match the crop.
//
// Input layout (little-endian; bytes past the end read as 0):
//   u8  crop      crop = v - 8            (-8..247: invalid, valid, too large)
//   u8  pflags    bit0: f32 margin follows (raw bits); else margin = (v >> 1) / 32
//   [f32 margin]
//   f32 background (raw bits)
//   u8  min_bbox  as int8 (-128..127)
//   image         tests/fuzz/fuzz_view.h
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "common/pose_check.h"
#include "fuzz_view.h"
#include "hbeo/kernels/adapter.h"

namespace k = hbeo::kernels;

namespace {

[[noreturn]] void fail(const char* why) {
  std::fprintf(stderr, "adapter_fuzz: %s\n", why);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  hbeo_fuzz::Reader rd{data, size};
  k::AdapterParams ap;
  ap.crop = int(rd.u8()) - 8;
  const uint8_t pflags = rd.u8();
  ap.margin = (pflags & 1) ? rd.f32() : float(pflags >> 1) / 32.0f;
  ap.background = rd.f32();
  ap.min_bbox = int(int8_t(rd.u8()));
  hbeo_fuzz::FuzzImage fi;
  hbeo_fuzz::decode_image(rd, &fi);

  // Exactly crop^2 outputs when the crop is valid; one element otherwise
  // (the adapter must fail before writing).
  const bool crop_ok = ap.crop >= 1 && ap.crop <= k::kAdapterMaxCrop;
  const std::size_t nc = crop_ok ? std::size_t(ap.crop) * std::size_t(ap.crop) : 1;
  std::unique_ptr<float[]> crop_depth(new float[nc]);
  std::unique_ptr<uint8_t[]> crop_mask(new uint8_t[nc]);
  k::AdapterInfo info;
  std::memset(&info, 0x7f, sizeof info);

  const hbeo::Status s =
      k::adapt_view(fi.img, fi.cam, ap, crop_depth.get(), crop_mask.get(), &info);
  if (s != hbeo::Status::kOk) return 0;
  if (!crop_ok) fail("kOk with an invalid crop size");

  const int W = fi.img.width, H = fi.img.height;
  if (W < 1 || H < 1 || W > k::kAdapterMaxWidth || H > k::kAdapterMaxHeight)
    fail("kOk with an invalid image size");
  const int* b = info.bbox;
  if (b[0] < 0 || b[1] < 0 || b[2] >= W || b[3] >= H || b[0] > b[2] || b[1] > b[3])
    fail("bounding box outside the image");
  if (b[2] - b[0] + 1 < ap.min_bbox || b[3] - b[1] + 1 < ap.min_bbox)
    fail("bounding box below min_bbox");
  if (info.mask_pixels < 1 || info.mask_pixels > (b[2] - b[0] + 1) * (b[3] - b[1] + 1))
    fail("mask_pixels out of range");
  const float vals[] = {info.center_px[0], info.center_px[1], info.side_px, info.d_min,
                        info.d_mean, info.metric_width};
  for (float v : vals)
    if (!std::isfinite(v) || !(v > 0.0f)) fail("info field not finite and positive");
  if (info.d_mean < info.d_min) fail("d_mean < d_min");
  hbeo::Pose ray{};
  std::memcpy(ray.R, info.ray_R, sizeof ray.R);
  if (const char* why = hbeo_test::check_pose(ray)) {
    std::fprintf(stderr, "adapter_fuzz: ray_R: %s\n", why);
    std::abort();
  }
  if (fi.cam.orthographic == 1)
    for (int i = 0; i < 9; ++i)
      if (info.ray_R[i] != ((i % 4 == 0) ? 1.0f : 0.0f)) fail("orthographic ray_R is not I");
  for (std::size_t i = 0; i < nc; ++i) {
    if (crop_mask[i] > 1) fail("crop mask not 0/1");
    if (crop_mask[i]) {
      if (!std::isfinite(crop_depth[i]) || crop_depth[i] < 0.0f)
        fail("masked crop depth not finite and >= 0");
    } else if (std::memcmp(&crop_depth[i], &ap.background, 4) != 0) {
      fail("background crop depth is not params.background");
    }
  }
  // Mirroring twice is the identity.
  std::unique_ptr<float[]> copy(new float[nc]);
  std::memcpy(copy.get(), crop_depth.get(), nc * sizeof(float));
  k::mirror_columns_f32(crop_depth.get(), ap.crop, ap.crop);
  k::mirror_columns_f32(crop_depth.get(), ap.crop, ap.crop);
  if (std::memcmp(copy.get(), crop_depth.get(), nc * sizeof(float)) != 0)
    fail("mirror_columns_f32 twice is not the identity");

  if (fi.cam.orthographic != 0) return 0;
  k::RectifyInfo ri;
  const hbeo::Status rs =
      k::rectify_view(fi.img, fi.cam, ap, info, crop_depth.get(), crop_mask.get(), &ri);
  if (rs != hbeo::Status::kOk) {
    if (rs != hbeo::Status::kInvalidArgument && rs != hbeo::Status::kBadDepth &&
        rs != hbeo::Status::kEmptyMask)
      fail("rectify_view returned an undocumented status");
    return 0;
  }
  int pixels = 0;
  for (std::size_t i = 0; i < nc; ++i) {
    if (crop_mask[i] > 1) fail("rectified mask not 0/1");
    if (crop_mask[i]) {
      ++pixels;
      if (!std::isfinite(crop_depth[i]) || crop_depth[i] < 0.0f)
        fail("rectified masked depth not finite and >= 0");
    } else if (std::memcmp(&crop_depth[i], &ap.background, 4) != 0) {
      fail("rectified background depth is not params.background");
    }
  }
  if (pixels != ri.crop_pixels || pixels < 1) fail("rectify crop_pixels does not match the mask");
  if (ri.gaps_filled < 0 || ri.gaps_filled > ri.crop_pixels) fail("rectify gaps_filled out of range");
  if (!std::isfinite(ri.metric_width) || !(ri.metric_width > 0.0f) || !std::isfinite(ri.z_min) ||
      !std::isfinite(ri.center_m[0]) || !std::isfinite(ri.center_m[1]))
    fail("rectify info not finite");
  return 0;
}
