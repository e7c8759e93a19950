#include "preview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb/stb_easy_font.h>
#pragma GCC diagnostic pop

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace hbeo::data {
namespace {

constexpr double kDeg = 180.0 / kPi;
constexpr int kLine = 12;  // stb_easy_font's line height, pixels
constexpr uint8_t kBand = 40, kText = 235;

struct Grey {
  int w, h;
  std::vector<uint8_t> px;
  Grey(int w_, int h_, uint8_t bg) : w(w_), h(h_), px(size_t(w_) * size_t(h_), bg) {}
  // stb_easy_font text at (x, y), clipped to [x, x_end).
  void text(int x, int y, int x_end, const std::string& s, uint8_t v) {
    static char buf[1 << 17];
    std::string t = s;
    for (char& ch : t)
      if (static_cast<unsigned char>(ch) < 32 || static_cast<unsigned char>(ch) > 126) ch = '?';
    const int quads = stb_easy_font_print(0, 0, &t[0], nullptr, buf, sizeof buf);
    for (int q = 0; q < quads; ++q) {
      float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
      for (int k = 0; k < 4; ++k) {
        float fx, fy;
        std::memcpy(&fx, buf + (q * 4 + k) * 16, 4);
        std::memcpy(&fy, buf + (q * 4 + k) * 16 + 4, 4);
        x0 = std::min(x0, fx), x1 = std::max(x1, fx), y0 = std::min(y0, fy), y1 = std::max(y1, fy);
      }
      for (int yy = y + int(y0); yy < y + int(y1); ++yy)
        for (int xx = x + int(x0); xx < x + int(x1); ++xx)
          if (xx >= 0 && yy >= 0 && xx < std::min(w, x_end) && yy < h) px[size_t(yy) * w + xx] = v;
    }
  }
};

std::array<double, 9> rotation_of(const float r[3]) {  // Rodrigues
  const double x = r[0], y = r[1], z = r[2];
  const double th = std::sqrt(x * x + y * y + z * z);
  std::array<double, 9> R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  if (th < 1e-12) return R;
  const double kx = x / th, ky = y / th, kz = z / th, s = std::sin(th), c = 1.0 - std::cos(th);
  const double K[9] = {0, -kz, ky, kz, 0, -kx, -ky, kx, 0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int m = 0; m < 3; ++m) kk += K[3 * i + m] * K[3 * m + j];
      R[size_t(3 * i + j)] += s * K[3 * i + j] + c * kk;
    }
  return R;
}

}  // namespace

ViewAngles view_angles_of(const float axis_angle[3]) {
  const std::array<double, 9> R = rotation_of(axis_angle);
  // The camera's direction in object coordinates, c = -R^T e_z.
  const double cx = -R[6], cy = -R[7], cz = -R[8];
  ViewAngles a;
  a.azimuth = std::atan2(cz, cx);
  if (a.azimuth < 0) a.azimuth += 2.0 * kPi;
  if (a.azimuth >= 2.0 * kPi) a.azimuth -= 2.0 * kPi;
  a.elevation = std::atan2(cy, std::hypot(cx, cz));
  const std::array<double, 9> M = view_rotation({a.azimuth, a.elevation, 0.0});
  // Rz(roll) = R M^T: its first column.
  const double c0 = R[0] * M[0] + R[1] * M[1] + R[2] * M[2];
  const double s0 = R[3] * M[0] + R[4] * M[1] + R[5] * M[2];
  a.roll = std::atan2(s0, c0);
  return a;
}

std::string view_label(const View& v) {
  const ViewAngles a = view_angles_of(v.axis_angle);
  long az = std::lround(a.azimuth * kDeg);
  if (az >= 360) az -= 360;
  char b[64];
  std::snprintf(b, sizeof b, "az %ld el %ld roll %ld", az, std::lround(a.elevation * kDeg), std::lround(a.roll * kDeg));
  return b;
}

std::string object_label(const Dataset& ds, const Object& ob) {
  const std::string cls = ob.class_id < ds.classes.size() ? ds.classes[ob.class_id] : "?";
  std::string s = ob.name + "  " + cls + "  " + split_name(ob.split) + "  ";
  if (ob.source == Source::kReal) {
    char b[48];
    std::snprintf(b, sizeof b, "real, longest extent %.2f m",
                  double(std::max({ob.metric_size[0], ob.metric_size[1], ob.metric_size[2]})));
    s += b;
  } else {
    s += "procedural";
  }
  return s;
}

bool write_preview(const Dataset& ds, const std::string& png, const PreviewOptions& o,
                   std::vector<std::string>* rows, std::string* error) {
  std::vector<std::vector<size_t>> by(ds.objects.size());
  for (size_t i = 0; i < ds.views.size(); ++i)
    if (ds.views[i].object < by.size()) by[ds.views[i].object].push_back(i);
  const int c = int(ds.crop), s = std::max(1, o.scale), tile = c * s, nview = std::max(1, o.views);
  const int nobj = int(std::min<size_t>(size_t(std::max(1, o.objects)), ds.objects.size()));
  if (nobj == 0) {
    *error = "preview: the file holds no objects";
    return false;
  }
  const int W = nview * tile;
  // The legend, wrapped to the image's width.
  std::vector<std::string> legend;
  for (std::string para : {std::string("column 1: the voxels seen from the object's right side (+Z): front (+X) to "
                                       "the right, up (+Y) up."),
                           std::string("columns 2-: its first views as stored, the network's input crop (camera +X "
                                       "right, +Y down; nearer = brighter), az el roll in degrees (docs/data.md).")}) {
    std::string line, word;
    para += " ";
    for (char ch : para) {
      if (ch != ' ') {
        word += ch;
        continue;
      }
      const std::string cand = line.empty() ? word : line + " " + word;
      if (!line.empty() && stb_easy_font_width(const_cast<char*>(cand.c_str())) > W - 4) {
        legend.push_back(line);
        line = word;
      } else {
        line = cand;
      }
      word.clear();
    }
    if (!line.empty()) legend.push_back(line);
  }
  const int top = int(legend.size()) * kLine + 4, row_h = kLine + 2 + tile + kLine + 2;
  const int H = top + nobj * row_h;
  Grey img(W, H, kBand);
  for (size_t i = 0; i < legend.size(); ++i) img.text(2, 2 + int(i) * kLine, W, legend[i], kText);
  const int g = int(ds.grid);
  for (int r = 0; r < nobj; ++r) {
    const size_t oi = size_t(r) * ds.objects.size() / size_t(nobj);
    const Object& ob = ds.objects[oi];
    const int y0 = top + r * row_h, ty = y0 + kLine + 2, ly = ty + tile + 1;
    rows->push_back(object_label(ds, ob));
    img.text(2, y0 + 1, W, rows->back(), kText);
    auto put = [&](int col, int x, int y, uint8_t v) {
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx)
          img.px[size_t(ty + y * s + dy) * size_t(W) + size_t(col * tile + x * s + dx)] = v;
    };
    // Column 0: any voxel along z, x to the right, y up.
    for (int y = 0; y < c; ++y)
      for (int x = 0; x < c; ++x) {
        const int vx = x * g / c, vy = g - 1 - y * g / c;
        int hit = 0;
        for (int vz = 0; vz < g && !hit && !ob.voxels.empty(); ++vz) hit = ob.voxel(g, vx, vy, vz);
        put(0, x, y, hit ? 200 : 0);
      }
    img.text(2, ly, tile, "voxels, right side", kText);
    for (int k = 1; k < nview; ++k) {
      if (size_t(k - 1) >= by[oi].size()) break;
      const View& v = ds.views[by[oi][size_t(k - 1)]];
      for (int y = 0; y < c; ++y)
        for (int x = 0; x < c; ++x) {
          const uint16_t q = v.depth[size_t(y) * c + x];
          const float d = decode_depth(q);
          put(k, x, y, q ? uint8_t(std::max(60, std::min(255, int(255 - d * 180)))) : 0);
        }
      img.text(k * tile + 2, ly, (k + 1) * tile, view_label(v), kText);
    }
  }
  if (!stbi_write_png(png.c_str(), W, H, 1, img.px.data(), W)) {
    *error = "preview: cannot write " + png;
    return false;
  }
  return true;
}

}  // namespace hbeo::data
