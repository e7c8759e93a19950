#include "picture.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "hbeo/kernels/so3.h"
#include "io.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

namespace hbeo::estimate {
namespace {

struct Rgb {
  uint8_t r, g, b;
};

struct Canvas {
  int w, h;
  std::vector<uint8_t> px;
  Canvas(int w_, int h_, Rgb bg) : w(w_), h(h_), px(std::size_t(w_) * h_ * 3) {
    for (std::size_t i = 0; i < px.size(); i += 3) px[i] = bg.r, px[i + 1] = bg.g, px[i + 2] = bg.b;
  }
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    uint8_t* p = &px[(std::size_t(y) * w + x) * 3];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
  void rect(int x0, int y0, int x1, int y1, Rgb c) {  // [x0, x1) x [y0, y1)
    for (int y = std::max(0, y0); y < std::min(h, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(w, x1); ++x) set(x, y, c);
  }
  void frame(int x0, int y0, int x1, int y1, Rgb c, int t = 1) {
    rect(x0, y0, x1, y0 + t, c);
    rect(x0, y1 - t, x1, y1, c);
    rect(x0, y0, x0 + t, y1, c);
    rect(x1 - t, y0, x1, y1, c);
  }
  // stb_easy_font text, scaled; returns the text's height in pixels.
  int text(int x, int y, const std::string& s, Rgb c, int scale = 2) {
    static char vbuf[200000];
    std::string t = s;
    for (char& ch : t)
      if (static_cast<unsigned char>(ch) < 32 || static_cast<unsigned char>(ch) > 126) ch = '?';
    const int quads = stb_easy_font_print(0, 0, &t[0], nullptr, vbuf, sizeof vbuf);
    for (int q = 0; q < quads; ++q) {
      float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
      for (int v = 0; v < 4; ++v) {
        float fx, fy;
        std::memcpy(&fx, vbuf + (q * 4 + v) * 16, 4);
        std::memcpy(&fy, vbuf + (q * 4 + v) * 16 + 4, 4);
        x0 = std::min(x0, fx), x1 = std::max(x1, fx), y0 = std::min(y0, fy), y1 = std::max(y1, fy);
      }
      rect(x + int(x0 * scale), y + int(y0 * scale), x + int(x1 * scale), y + int(y1 * scale), c);
    }
    return 12 * scale;
  }
};

Rgb grey(float t) {  // t in [0, 1]
  const int v = int(std::lround(std::clamp(t, 0.0f, 1.0f) * 255.0f));
  return {uint8_t(v), uint8_t(v), uint8_t(v)};
}

// A perceptual blue -> cyan -> green -> yellow -> red ramp (near = red).
Rgb ramp(float t) {
  static const float stops[5][3] = {
      {48, 18, 160}, {30, 150, 230}, {60, 210, 90}, {245, 220, 40}, {225, 40, 30}};
  t = std::clamp(t, 0.0f, 1.0f) * 4.0f;
  const int i = std::min(3, int(t));
  const float f = t - float(i);
  return {uint8_t(stops[i][0] + f * (stops[i + 1][0] - stops[i][0])),
          uint8_t(stops[i][1] + f * (stops[i + 1][1] - stops[i][1])),
          uint8_t(stops[i][2] + f * (stops[i + 1][2] - stops[i][2]))};
}

Rgb mix(Rgb a, Rgb b, float t) {
  return {uint8_t(a.r + t * (b.r - a.r)), uint8_t(a.g + t * (b.g - a.g)), uint8_t(a.b + t * (b.b - a.b))};
}

// Outline of a w x h display mask drawn at (ox, oy), `thick` pixels inward.
void outline(Canvas* c, int ox, int oy, int w, int h, const std::vector<uint8_t>& m, Rgb col,
             int thick) {
  auto in = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && m[std::size_t(y) * w + x]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!in(x, y)) continue;
      bool edge = false;
      for (int d = 1; d <= thick && !edge; ++d)
        edge = !in(x - d, y) || !in(x + d, y) || !in(x, y - d) || !in(x, y + d);
      if (edge) c->set(ox + x, oy + y, col);
    }
}

std::string fmt_range(float lo, float hi) {
  char b[96];
  std::snprintf(b, sizeof b, "light %.2f m .. dark %.2f m", double(lo), double(hi));
  return b;
}

const Rgb kBg{28, 28, 32}, kText{230, 230, 230}, kDim{160, 160, 170}, kMaskCol{60, 240, 90},
    kMapCol{255, 70, 200}, kCropCol{250, 210, 60};

}  // namespace

bool write_picture(const std::string& path, const PictureInput& in, const Estimator& est,
                   const Result& r, std::string* err) {
  const ModelDesc& m = *est.model();
  const FrameState& f = est.frame();
  const int crop = m.input;
  if (f.crop_depth == nullptr || f.crop_mask == nullptr || in.metres == nullptr) {
    *err = "picture: no adapted frame to draw";
    return false;
  }
  // --- the MAP candidate's render (crop frame), as the verifier draws it.
  CropCamera cam = f.camera;
  if (cam.size == 0) cam = crop_camera(m, f.adapter, /*pinhole=*/true, /*perspective=*/false);
  const kernels::VoxelGrid* shape = f.shape;
  std::unique_ptr<kernels::VoxelGrid> decoded;
  if (shape == nullptr && f.head != nullptr) {  // likelihood / point modes decode nothing
    const int g = m.grid;
    std::vector<float> occ(std::size_t(g) * g * g), occ_m;
    decode_shape(m, f.head, occ.data(), nullptr);
    if (f.head_mirror != nullptr) {
      occ_m.resize(occ.size());
      decode_shape(m, f.head_mirror, occ_m.data(), nullptr);
      for (int z = 0; z < g; ++z)
        for (int i = 0; i < g * g; ++i) {
          float& o = occ[i + g * g * z];
          o = 0.5f * (o + occ_m[i + g * g * (g - 1 - z)]);
        }
    }
    decoded = std::make_unique<kernels::VoxelGrid>();
    if (ok(kernels::voxel_grid_build_f32(occ.data(), g, m.shape_threshold, decoded.get())))
      shape = decoded.get();
  }
  float Rc[9];
  if (r.n_top > 0) {
    kernels::so3_exp(r.top[0].r_crop, Rc);
  } else {  // R_crop = ray_R^T R_map
    float Rt[9];
    kernels::so3_transpose(r.ray_R, Rt);
    kernels::so3_mul(Rt, r.map.R, Rc);
  }
  std::vector<uint8_t> sil(std::size_t(crop) * crop, 0);
  std::vector<float> cdep(std::size_t(crop) * crop, cam.background);
  bool rendered = false;
  if (shape != nullptr && shape->occupied > 0) {
    RenderTargets t;
    t.silhouette = sil.data();
    t.depth = cdep.data();
    kernels::OrthoFit fit{};
    if (ok(render_candidate(*shape, Rc, cam, t, &fit))) {
      normalize_candidate_depth(sil.data(), cdep.data(), crop, fit.side, cam.background, cdep.data());
      rendered = true;
    }
  }

  // --- layout
  const int W = in.width, H = in.height;
  const float s = std::min(480.0f / float(H), 640.0f / float(W));
  const int aw = std::max(1, int(std::lround(W * s))), ah = std::max(1, int(std::lround(H * s)));
  const int cz = std::max(2, 320 / crop);  // crop zoom
  const int cw = crop * cz;
  const int pad = 16, title = 34;
  const int footer = int(in.footer.size()) * 24 + 40;
  const int cw_total = pad + aw + pad + cw + pad + cw + pad;
  const int body = std::max(ah + 30, cw + 52);
  const int chh = title + body + footer + pad;
  Canvas c(std::max(cw_total, 1000), chh, kBg);
  const int ya = title, xa = pad, xb = xa + aw + pad, xc = xb + cw + pad;
  c.text(xa, 8, "input depth", kText);
  c.text(xb, 8, "network input crop", kText);
  c.text(xc, 8, rendered ? "MAP candidate on the crop" : "MAP candidate: no render", kText);

  // Panel A: full input depth (near bright), invalid black.
  std::vector<float> valid;
  for (int i = 0; i < W * H; ++i)
    if (in.metres[i] > 0) valid.push_back(in.metres[i]);
  float lo = 0, hi = 1;
  if (!valid.empty()) {
    std::sort(valid.begin(), valid.end());
    lo = valid[valid.size() / 100];
    hi = valid[valid.size() - 1 - valid.size() / 100];
    if (!(hi > lo)) hi = lo + 1e-3f;
  }
  std::vector<uint8_t> dmask(std::size_t(aw) * ah);
  for (int y = 0; y < ah; ++y)
    for (int x = 0; x < aw; ++x) {
      const int sx = std::min(W - 1, int(x / s)), sy = std::min(H - 1, int(y / s));
      const float d = in.metres[std::size_t(sy) * W + sx];
      c.set(xa + x, ya + y, d > 0 ? grey(0.92f - 0.75f * (d - lo) / (hi - lo)) : Rgb{0, 0, 0});
      dmask[std::size_t(y) * aw + x] = in.mask[std::size_t(sy) * W + sx];
    }
  outline(&c, xa, ya, aw, ah, dmask, kMaskCol, 2);
  {
    const float half = 0.5f * f.adapter.side_px;
    const int x0 = xa + int(std::lround((f.adapter.center_px[0] - half) * s));
    const int y0 = ya + int(std::lround((f.adapter.center_px[1] - half) * s));
    const int x1 = xa + int(std::lround((f.adapter.center_px[0] + half) * s));
    const int y1 = ya + int(std::lround((f.adapter.center_px[1] + half) * s));
    // Clip the square to the panel.
    const int cx0 = std::max(xa, x0), cy0 = std::max(ya, y0), cx1 = std::min(xa + aw, x1),
              cy1 = std::min(ya + ah, y1);
    if (cx1 > cx0 && cy1 > cy0) c.frame(cx0, cy0, cx1, cy1, kCropCol, 1);
  }
  c.frame(xa - 1, ya - 1, xa + aw + 1, ya + ah + 1, kDim, 1);

  // Panels B and C: the crop at zoom cz. Crop depth: relative to the nearest
  // masked depth, in crop widths; one scale for input and render.
  float cmax = 1e-3f;
  for (int i = 0; i < crop * crop; ++i)
    if (f.crop_mask[i]) cmax = std::max(cmax, f.crop_depth[i]);
  for (int i = 0; i < crop * crop; ++i)
    if (sil[i]) cmax = std::max(cmax, cdep[i]);
  auto crop_grey = [&](int i) {
    return f.crop_mask[i] ? grey(0.9f - 0.6f * f.crop_depth[i] / cmax) : Rgb{12, 12, 14};
  };
  std::vector<uint8_t> zin(std::size_t(cw) * cw), zsil(std::size_t(cw) * cw);
  for (int y = 0; y < cw; ++y)
    for (int x = 0; x < cw; ++x) {
      const int i = (y / cz) * crop + x / cz;
      const Rgb base = crop_grey(i);
      c.set(xb + x, ya + y, base);
      Rgb over = mix(base, Rgb{0, 0, 0}, 0.55f);
      if (sil[i]) over = mix(over, ramp(1.0f - cdep[i] / cmax), 0.8f);
      c.set(xc + x, ya + y, over);
      zin[std::size_t(y) * cw + x] = f.crop_mask[i];
      zsil[std::size_t(y) * cw + x] = sil[i];
    }
  outline(&c, xb, ya, cw, cw, zsil, kMapCol, 2);
  outline(&c, xc, ya, cw, cw, zin, kMaskCol, 2);
  c.frame(xb - 1, ya - 1, xb + cw + 1, ya + cw + 1, kDim, 1);
  c.frame(xc - 1, ya - 1, xc + cw + 1, ya + cw + 1, kDim, 1);
  // Legends under the crops.
  const int yl = ya + cw + 8;
  c.rect(xb, yl + 4, xb + 14, yl + 18, kMapCol);
  c.text(xb + 20, yl, "MAP silhouette", kDim);
  c.rect(xc, yl + 4, xc + 14, yl + 18, kMaskCol);
  c.text(xc + 20, yl, "input mask", kDim);
  for (int k = 0; k < 5; ++k) c.rect(xc + 12 * k, yl + 28, xc + 12 + 12 * k, yl + 42, ramp(1.0f - k / 4.0f));
  c.text(xc + 66, yl + 24, "MAP depth near..far", kDim);
  // Legend of panel A.
  const int yla = ya + ah + 8;
  c.rect(xa, yla + 4, xa + 14, yla + 18, kMaskCol);
  c.text(xa + 20, yla, "mask", kDim);
  c.frame(xa + 90, yla + 4, xa + 104, yla + 18, kCropCol, 2);
  c.text(xa + 110, yla, "crop square", kDim);
  c.text(xa + 270, yla, fmt_range(lo, hi), kDim);

  int yf = title + body + 16;
  for (const std::string& line : in.footer) yf += c.text(pad, yf, line, kText);
  return write_png8(path, c.w, c.h, 3, c.px.data(), err);
}

}  // namespace hbeo::estimate
