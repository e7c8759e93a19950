// Shared input decoding of the fuzz targets: a byte reader and a depth image
// + camera built from fuzz bytes, with every buffer allocated at exactly its
// size (width * height elements) so that ASan sees any read past it.
//
// Image layout (after the target's own header), little-endian, bytes past the
// end of the input read as 0:
//   u8  flags   bit0 depth in uint16 mm (else float metres)
//               bit1 large sizes (u16 each: width = v % 1300 - 8, height = v % 1100 - 8,
//                    up to past the 1280 x 1024 bound); else u8 each, v % 80 - 2
//               bit2 both depth pointers (bit0 clear) or none (bit0 set)
//               bit3 mask pointer null
//               bit4 rectangle mask: 4 x u8 x0 y0 x1 y1 (bytes 0..255 scaled to
//                    the image), pattern bytes below punch holes (bit 6)
//   dims    as bit1 says
//   f32 fx, fy, cx, cy      raw bits (NaN, Inf, <= 0, far outside: all reachable)
//   u8  projection          v & 3 -> orthographic = {0, 1, -1, 2}[v & 3]
//   8 x u32 palette         depth values: float bits for metres, low 16 bits for mm
//   [4 x u8 rectangle]      bit4 only
//   pattern bytes P (the rest, length L): pixel i has
//       mask  = P[2i mod L] & 0x81            (0, 1, 0x80 or 0x81; 0 when L = 0)
//       depth = palette[P[(2i + 1) mod L] & 7]
//   so short patterns tile large images and long ones set each pixel.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>

#include "hbeo/kernels/adapter.h"

namespace hbeo_fuzz {

struct Reader {
  const uint8_t* p;
  std::size_t n;
  uint8_t u8() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  uint16_t u16() { return uint16_t(u8() | (u8() << 8)); }
  uint32_t u32() { return uint32_t(u16()) | (uint32_t(u16()) << 16); }
  float f32() {
    const uint32_t b = u32();
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  }
};

// Owns the exact-size buffers behind a DepthImage.
struct FuzzImage {
  hbeo::kernels::DepthImage img;
  hbeo::kernels::Camera cam{};
  std::unique_ptr<float[]> depth_m;
  std::unique_ptr<uint16_t[]> depth_mm;
  std::unique_ptr<uint8_t[]> mask;
};

inline void decode_image(Reader& rd, FuzzImage* out) {
  const uint8_t flags = rd.u8();
  int w, h;
  if (flags & 2) {
    w = int(rd.u16() % 1300) - 8;
    h = int(rd.u16() % 1100) - 8;
  } else {
    w = int(rd.u8() % 80) - 2;
    h = int(rd.u8() % 80) - 2;
  }
  out->cam.fx = rd.f32();
  out->cam.fy = rd.f32();
  out->cam.cx = rd.f32();
  out->cam.cy = rd.f32();
  static const int kProj[4] = {0, 1, -1, 2};
  out->cam.orthographic = kProj[rd.u8() & 3];
  uint32_t palette[8];
  for (uint32_t& v : palette) v = rd.u32();
  int rect[4] = {0, 0, 0, 0};
  if (flags & 16)
    for (int& v : rect) v = rd.u8();

  // Exact sizes; a degenerate size still gets non-null one-element buffers
  // (the adapter must reject it before reading).
  const std::size_t n = (w > 0 && h > 0) ? std::size_t(w) * std::size_t(h) : 1;
  // bit0/bit2: metres only, mm only, both (bit2), neither (bit0 + bit2).
  const bool mm = flags & 1;
  const bool odd = flags & 4;
  const bool want_m = !mm;
  const bool want_mm = odd ? !mm : mm;
  if (want_m) out->depth_m.reset(new float[n]);
  if (want_mm) out->depth_mm.reset(new uint16_t[n]);
  out->mask.reset(new uint8_t[n]);

  const uint8_t* P = rd.p;
  const std::size_t L = rd.n;
  float pal_m[8];
  uint16_t pal_mm[8];
  for (int k = 0; k < 8; ++k) {
    std::memcpy(&pal_m[k], &palette[k], 4);
    pal_mm[k] = uint16_t(palette[k] & 0xffff);
  }
  const bool rect_mode = flags & 16;
  const int W = w > 0 ? w : 1;
  const int H = h > 0 ? h : 1;
  const int rx0 = rect[0] * W / 256, ry0 = rect[1] * H / 256;
  const int rx1 = rect[2] * W / 256, ry1 = rect[3] * H / 256;
  // Pattern positions 2i and 2i + 1 (mod L), advanced without a division.
  std::size_t jm = 0, jd = L > 1 ? 1 : 0;
  int x = 0, y = 0;  // pixel i = x + W y
  for (std::size_t i = 0; i < n; ++i, x = (x + 1 == W) ? 0 : x + 1, y += (x == 0)) {
    const uint8_t pm = L ? P[jm] : 0;
    const uint8_t pd = L ? P[jd] : 0;
    if (L) {
      jm += 2;
      jd += 2;
      while (jm >= L) jm -= L;
      while (jd >= L) jd -= L;
    }
    uint8_t m;
    if (rect_mode) {
      m = (x >= rx0 && x <= rx1 && y >= ry0 && y <= ry1 && !(pm & 64)) ? 1 : 0;
    } else {
      m = pm & 0x81;
    }
    out->mask[i] = m;
    if (out->depth_m) out->depth_m[i] = pal_m[pd & 7];
    if (out->depth_mm) out->depth_mm[i] = pal_mm[pd & 7];
  }
  rd.p += L;
  rd.n = 0;

  out->img.width = w;
  out->img.height = h;
  out->img.depth_m = out->depth_m.get();
  out->img.depth_mm = out->depth_mm.get();
  out->img.mask = (flags & 8) ? nullptr : out->mask.get();
}

}  // namespace hbeo_fuzz
