// Sample frame file (.hbf) of the firmware demo: a 16-bit depth image (mm),
// its mask, pinhole intrinsics and the ground-truth pose. Only the region of
// interest is stored; the rest of the image is background (depth 0, mask 0).
//
// Little-endian layout:
//   char magic[8] "HBEOFRM1" | u32 width, height, class_id, reserved
//   f32 fx, fy, cx, cy | f32 R_gt[9] (p_cam = R p_obj) | f32 t_gt[3] (m)
//   f32 scale (m, object frame [-0.5,0.5]^3 to metres) | u32 roi x0, y0, w, h
//   char name[32] | u16 depth_mm[w*h] | u8 mask[w*h]
// Reading uses caller buffers and stdio only: no heap, as on a controller.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "hbeo/estimator.h"

namespace hbeo::demo {

constexpr char kFrameMagic[8] = {'H', 'B', 'E', 'O', 'F', 'R', 'M', '1'};
constexpr int kFrameMaxW = 640;
constexpr int kFrameMaxH = 480;

struct FrameHeader {
  uint32_t width, height, class_id, reserved;
  float fx, fy, cx, cy;
  float R_gt[9];
  float t_gt[3];
  float scale;
  uint32_t roi[4];  // x0, y0, w, h
  char name[32];
};

// The estimator's view of a frame read into depth_mm / mask (pinhole camera).
inline hbeo::View frame_view(const FrameHeader& h, const uint16_t* depth_mm, const uint8_t* mask) {
  hbeo::View v;
  v.image.width = int(h.width);
  v.image.height = int(h.height);
  v.image.depth_mm = depth_mm;
  v.image.mask = mask;
  v.camera = hbeo::kernels::Camera{h.fx, h.fy, h.cx, h.cy, 0};
  return v;
}

// Fills depth_mm / mask (width x height, capacity cap each) from path.
// Returns false on any malformed or oversize file.
inline bool read_frame(const char* path, FrameHeader* h, uint16_t* depth_mm,
                       uint8_t* mask, std::size_t cap) {
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) return false;
  char magic[8];
  bool ok = std::fread(magic, 1, 8, f) == 8 && std::memcmp(magic, kFrameMagic, 8) == 0 &&
            std::fread(h, sizeof(FrameHeader), 1, f) == 1;
  static_assert(sizeof(FrameHeader) == 4 * 4 + 4 * 4 + 9 * 4 + 3 * 4 + 4 + 4 * 4 + 32,
                "FrameHeader must have no padding");
  if (ok) {
    h->name[31] = 0;
    const uint32_t W = h->width, H = h->height, x0 = h->roi[0], y0 = h->roi[1],
                   w = h->roi[2], hh = h->roi[3];
    ok = W >= 1 && H >= 1 && W <= uint32_t(kFrameMaxW) && H <= uint32_t(kFrameMaxH) &&
         std::size_t(W) * H <= cap && x0 <= W && y0 <= H && w <= W - x0 && hh <= H - y0;
    if (ok) {
      std::memset(depth_mm, 0, std::size_t(W) * H * sizeof(uint16_t));
      std::memset(mask, 0, std::size_t(W) * H);
      for (uint32_t y = 0; ok && y < hh; ++y)
        ok = std::fread(depth_mm + (y0 + y) * W + x0, sizeof(uint16_t), w, f) == w;
      for (uint32_t y = 0; ok && y < hh; ++y)
        ok = std::fread(mask + (y0 + y) * W + x0, 1, w, f) == w;
    }
  }
  std::fclose(f);
  return ok;
}

}  // namespace hbeo::demo
