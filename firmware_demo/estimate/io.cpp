#include "io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace hbeo::estimate {
namespace {

constexpr int kMaxSide = 16384;

bool slurp(const std::string& path, std::string* bytes, std::string* err) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *err = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  bytes->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  if (f.bad()) {
    *err = path + ": read error";
    return false;
  }
  if (bytes->empty()) {
    *err = path + ": empty file";
    return false;
  }
  return true;
}

bool is_png(const std::string& b) {
  return b.size() >= 8 && std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0;
}

const stbi_uc* u8p(const std::string& b) { return reinterpret_cast<const stbi_uc*>(b.data()); }

bool size_ok(int w, int h, const std::string& path, std::string* err) {
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide) {
    *err = path + ": image size " + std::to_string(w) + "x" + std::to_string(h) +
           " out of range (1.." + std::to_string(kMaxSide) + ")";
    return false;
  }
  return true;
}

float valid_or_zero(double v) { return std::isfinite(v) && v > 0 ? float(v) : 0.0f; }

bool read_png_depth(const std::string& path, const std::string& b, double scale, DepthMap* out,
                    std::string* err) {
  int w = 0, h = 0, comp = 0;
  if (!stbi_info_from_memory(u8p(b), int(b.size()), &w, &h, &comp)) {
    *err = path + ": not a readable PNG (" + stbi_failure_reason() + ")";
    return false;
  }
  if (!stbi_is_16_bit_from_memory(u8p(b), int(b.size()))) {
    *err = path + ": an 8-bit PNG; depth needs a 16-bit PNG (millimetres, or --depth-scale units per metre)";
    return false;
  }
  if (comp != 1) {
    *err = path + ": depth PNG has " + std::to_string(comp) +
           " channels; depth needs one (16-bit greyscale)";
    return false;
  }
  if (!size_ok(w, h, path, err)) return false;
  stbi_us* px = stbi_load_16_from_memory(u8p(b), int(b.size()), &w, &h, &comp, 1);
  if (px == nullptr) {
    *err = path + ": PNG decode failed (" + stbi_failure_reason() + ")";
    return false;
  }
  const std::size_t n = std::size_t(w) * h;
  out->width = w;
  out->height = h;
  out->format = "png16";
  out->metres.resize(n);
  for (std::size_t i = 0; i < n; ++i) out->metres[i] = px[i] ? float(px[i] / scale) : 0.0f;
  if (scale == 1000.0) out->mm.assign(px, px + n);
  else out->mm.clear();
  stbi_image_free(px);
  return true;
}

// PFM: "Pf\n<w> <h>\n<scale>\n" then w*h float32, bottom row first; a
// negative scale means little-endian.
bool read_pfm(const std::string& path, const std::string& b, DepthMap* out, std::string* err) {
  if (b.size() >= 2 && b[0] == 'P' && b[1] == 'F') {
    *err = path + ": a colour (3-channel) PFM; depth needs a one-channel PFM (\"Pf\")";
    return false;
  }
  std::size_t pos = 2;
  auto token = [&](std::string* t) {
    while (pos < b.size() && std::isspace(static_cast<unsigned char>(b[pos]))) ++pos;
    std::size_t s = pos;
    while (pos < b.size() && !std::isspace(static_cast<unsigned char>(b[pos]))) ++pos;
    *t = b.substr(s, pos - s);
    return !t->empty();
  };
  std::string tw, th, ts;
  if (!token(&tw) || !token(&th) || !token(&ts) || pos >= b.size()) {
    *err = path + ": truncated PFM header";
    return false;
  }
  ++pos;  // the single whitespace character after the scale
  char* e1 = nullptr;
  char* e2 = nullptr;
  char* e3 = nullptr;
  const long w = std::strtol(tw.c_str(), &e1, 10), h = std::strtol(th.c_str(), &e2, 10);
  const double sc = std::strtod(ts.c_str(), &e3);
  if (*e1 || *e2 || *e3 || !std::isfinite(sc) || sc == 0) {
    *err = path + ": bad PFM header";
    return false;
  }
  if (!size_ok(int(w), int(h), path, err)) return false;
  const std::size_t n = std::size_t(w) * std::size_t(h);
  if (b.size() - pos < n * 4) {
    *err = path + ": PFM data truncated (" + std::to_string(b.size() - pos) + " bytes, need " +
           std::to_string(n * 4) + ")";
    return false;
  }
  const bool little = sc < 0;
  out->width = int(w);
  out->height = int(h);
  out->format = "pfm";
  out->mm.clear();
  out->metres.resize(n);
  const unsigned char* p = reinterpret_cast<const unsigned char*>(b.data()) + pos;
  for (long y = 0; y < h; ++y)
    for (long x = 0; x < w; ++x) {
      const unsigned char* q = p + 4 * (std::size_t(y) * w + x);
      uint32_t u = little ? uint32_t(q[0]) | uint32_t(q[1]) << 8 | uint32_t(q[2]) << 16 | uint32_t(q[3]) << 24
                          : uint32_t(q[3]) | uint32_t(q[2]) << 8 | uint32_t(q[1]) << 16 | uint32_t(q[0]) << 24;
      float f;
      std::memcpy(&f, &u, 4);
      out->metres[std::size_t(h - 1 - y) * w + x] = valid_or_zero(f);  // bottom row first
    }
  return true;
}

// .npy v1/v2/v3: magic, version, header length, a Python dict literal
// {'descr': '<f4', 'fortran_order': False, 'shape': (H, W), }.
bool read_npy(const std::string& path, const std::string& b, double scale, DepthMap* out,
              std::string* err) {
  if (b.size() < 10) {
    *err = path + ": truncated .npy header";
    return false;
  }
  const unsigned char* u = reinterpret_cast<const unsigned char*>(b.data());
  const int major = u[6];
  std::size_t hlen, start;
  if (major == 1) {
    hlen = std::size_t(u[8]) | std::size_t(u[9]) << 8;
    start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) {
      *err = path + ": truncated .npy header";
      return false;
    }
    hlen = std::size_t(u[8]) | std::size_t(u[9]) << 8 | std::size_t(u[10]) << 16 | std::size_t(u[11]) << 24;
    start = 12;
  } else {
    *err = path + ": unsupported .npy version " + std::to_string(major);
    return false;
  }
  if (b.size() < start + hlen) {
    *err = path + ": truncated .npy header";
    return false;
  }
  const std::string hdr = b.substr(start, hlen);
  auto value_of = [&](const char* key) -> std::string {
    std::size_t k = hdr.find(key);
    if (k == std::string::npos) return "";
    k = hdr.find(':', k);
    if (k == std::string::npos) return "";
    std::size_t s = k + 1;
    while (s < hdr.size() && hdr[s] == ' ') ++s;
    if (s < hdr.size() && hdr[s] == '(') {
      std::size_t e = hdr.find(')', s);
      return e == std::string::npos ? "" : hdr.substr(s, e - s + 1);
    }
    std::size_t e = hdr.find_first_of(",}", s);
    return e == std::string::npos ? "" : hdr.substr(s, e - s);
  };
  std::string descr = value_of("'descr'");
  const std::string fortran = value_of("'fortran_order'");
  const std::string shape = value_of("'shape'");
  descr.erase(std::remove_if(descr.begin(), descr.end(), [](char c) { return c == '\'' || c == '"' || c == ' '; }),
              descr.end());
  if (descr.empty() || shape.empty() || fortran.empty()) {
    *err = path + ": .npy header lacks descr, fortran_order or shape";
    return false;
  }
  int elem = 0;
  bool is_float = true;
  if (descr == "<f4" || descr == "=f4") elem = 4;
  else if (descr == "<f8" || descr == "=f8") elem = 8;
  else if (descr == "<u2" || descr == "=u2") elem = 2, is_float = false;
  else {
    *err = path + ": .npy dtype " + descr + " not supported (float32/float64 metres, or uint16 depth units)";
    return false;
  }
  std::vector<long> dims;
  for (std::size_t i = 1; i < shape.size();) {
    while (i < shape.size() && !std::isdigit(static_cast<unsigned char>(shape[i]))) ++i;
    if (i >= shape.size()) break;
    char* e = nullptr;
    dims.push_back(std::strtol(shape.c_str() + i, &e, 10));
    i = std::size_t(e - shape.c_str());
  }
  if (dims.size() == 3 && dims[2] == 1) dims.pop_back();
  if (dims.size() != 2) {
    *err = path + ": .npy shape " + shape + " is not an image (H, W) or (H, W, 1)";
    return false;
  }
  const long h = dims[0], w = dims[1];
  if (!size_ok(int(w), int(h), path, err)) return false;
  const bool fortran_order = fortran.find("True") != std::string::npos;
  const std::size_t n = std::size_t(w) * std::size_t(h);
  const std::size_t data = start + hlen;
  if (b.size() - data < n * elem) {
    *err = path + ": .npy data truncated";
    return false;
  }
  out->width = int(w);
  out->height = int(h);
  out->format = "npy";
  out->mm.clear();
  out->metres.resize(n);
  for (long y = 0; y < h; ++y)
    for (long x = 0; x < w; ++x) {
      const std::size_t src = fortran_order ? std::size_t(x) * h + y : std::size_t(y) * w + x;
      const char* q = b.data() + data + src * elem;
      double v;
      if (elem == 4) {
        float f;
        std::memcpy(&f, q, 4);
        v = f;
      } else if (elem == 8) {
        std::memcpy(&v, q, 8);
      } else {
        uint16_t s;
        std::memcpy(&s, q, 2);
        v = s / scale;
      }
      out->metres[std::size_t(y) * w + x] = valid_or_zero(v);
    }
  (void)is_float;
  return true;
}

// Numbers of a YAML flow or block sequence starting after position pos.
bool numbers_after(const std::string& t, std::size_t pos, int n, double* v) {
  int got = 0;
  while (pos < t.size() && got < n) {
    const char c = t[pos];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.' ||
        ((c == '-' || c == '+') && pos + 1 < t.size() &&
         (std::isdigit(static_cast<unsigned char>(t[pos + 1])) || t[pos + 1] == '.'))) {
      char* e = nullptr;
      v[got++] = std::strtod(t.c_str() + pos, &e);
      pos = std::size_t(e - t.c_str());
      if (e == t.c_str()) return false;
    } else if (std::isspace(static_cast<unsigned char>(c)) || c == '[' || c == ',' || c == '-') {
      ++pos;
    } else {
      return false;  // another key before n numbers
    }
  }
  return got == n;
}

// Position just after "key:" at the start of a line (after indentation).
std::size_t find_key(const std::string& t, const std::string& key, std::size_t from = 0) {
  for (std::size_t p = t.find(key + ":", from); p != std::string::npos; p = t.find(key + ":", p + 1)) {
    std::size_t s = p;
    while (s > 0 && (t[s - 1] == ' ' || t[s - 1] == '\t')) --s;
    if (s == 0 || t[s - 1] == '\n') return p + key.size() + 1;
  }
  return std::string::npos;
}

bool int_key(const std::string& t, const char* key, int* out) {
  const std::size_t p = find_key(t, key);
  if (p == std::string::npos) return false;
  double v;
  if (!numbers_after(t, p, 1, &v)) return false;
  *out = int(v);
  return true;
}

bool write_file(const std::string& path, const std::string& bytes, std::string* err) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
  f.close();
  if (!f) {
    *err = path + ": cannot write";
    return false;
  }
  return true;
}

uint32_t crc32(const unsigned char* p, std::size_t n, uint32_t c = 0xffffffffu) {
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c;
}

void put32(std::string* s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s->push_back(char((v >> (8 * k)) & 0xff));
}

void chunk(std::string* png, const char type[4], const std::string& data) {
  put32(png, uint32_t(data.size()));
  std::string td(type, 4);
  td += data;
  png->append(td);
  put32(png, crc32(reinterpret_cast<const unsigned char*>(td.data()), td.size()) ^ 0xffffffffu);
}

}  // namespace

bool read_depth(const std::string& path, double depth_scale, DepthMap* out, std::string* err) {
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    *err = "--depth-scale must be a positive number (depth units per metre)";
    return false;
  }
  std::string b;
  if (!slurp(path, &b, err)) return false;
  if (is_png(b)) return read_png_depth(path, b, depth_scale, out, err);
  if (b.size() >= 2 && b[0] == 'P' && (b[1] == 'f' || b[1] == 'F')) return read_pfm(path, b, out, err);
  if (b.size() >= 6 && std::memcmp(b.data(), "\x93NUMPY", 6) == 0)
    return read_npy(path, b, depth_scale, out, err);
  *err = path + ": unsupported depth format (a 16-bit PNG, a one-channel PFM or a .npy array)";
  return false;
}

bool read_mask(const std::string& path, int* width, int* height, std::vector<uint8_t>* mask,
               std::string* err) {
  std::string b;
  if (!slurp(path, &b, err)) return false;
  if (!is_png(b)) {
    *err = path + ": the mask must be a PNG";
    return false;
  }
  int w = 0, h = 0, comp = 0;
  if (!stbi_info_from_memory(u8p(b), int(b.size()), &w, &h, &comp)) {
    *err = path + ": not a readable PNG (" + stbi_failure_reason() + ")";
    return false;
  }
  if (!size_ok(w, h, path, err)) return false;
  stbi_us* px = stbi_load_16_from_memory(u8p(b), int(b.size()), &w, &h, &comp, 0);
  if (px == nullptr) {
    *err = path + ": PNG decode failed (" + stbi_failure_reason() + ")";
    return false;
  }
  const int colour = comp >= 3 ? 3 : 1;
  const std::size_t n = std::size_t(w) * h;
  mask->assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < colour; ++c)
      if (px[i * comp + c] != 0) (*mask)[i] = 1;
  stbi_image_free(px);
  *width = w;
  *height = h;
  return true;
}

bool parse_camera_info(const std::string& t, CameraInfo* out, std::string* err) {
  double K[9];
  std::size_t p = find_key(t, "K");
  if (p == std::string::npos) p = find_key(t, "k");
  if (p == std::string::npos) {
    const std::size_t cm = find_key(t, "camera_matrix");
    if (cm != std::string::npos) p = find_key(t, "data", cm);
  }
  if (p == std::string::npos) {
    *err = "no K: (or camera_matrix: data:) matrix";
    return false;
  }
  if (!numbers_after(t, p, 9, K)) {
    *err = "the K matrix does not hold 9 numbers";
    return false;
  }
  out->fx = K[0];
  out->cx = K[2];
  out->fy = K[4];
  out->cy = K[5];
  out->width = out->height = 0;
  if (!int_key(t, "width", &out->width)) int_key(t, "image_width", &out->width);
  if (!int_key(t, "height", &out->height)) int_key(t, "image_height", &out->height);
  return true;
}

bool read_camera_info(const std::string& path, CameraInfo* out, std::string* err) {
  std::string b;
  if (!slurp(path, &b, err)) return false;
  std::string e;
  if (!parse_camera_info(b, out, &e)) {
    *err = path + ": " + e;
    return false;
  }
  return true;
}

bool write_png16(const std::string& path, int width, int height, const uint16_t* pixels,
                 std::string* err) {
  if (width < 1 || height < 1 || pixels == nullptr) {
    *err = path + ": nothing to write";
    return false;
  }
  std::string raw;
  raw.reserve(std::size_t(height) * (1 + 2 * std::size_t(width)));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);  // filter: none
    for (int x = 0; x < width; ++x) {
      const uint16_t v = pixels[std::size_t(y) * width + x];
      raw.push_back(char(v >> 8));
      raw.push_back(char(v & 0xff));
    }
  }
  int zlen = 0;
  unsigned char* z = stbi_zlib_compress(reinterpret_cast<unsigned char*>(&raw[0]), int(raw.size()), &zlen, 8);
  if (z == nullptr) {
    *err = path + ": compression failed";
    return false;
  }
  std::string png("\x89PNG\r\n\x1a\n", 8), ihdr;
  put32(&ihdr, uint32_t(width));
  put32(&ihdr, uint32_t(height));
  ihdr += std::string("\x10\x00\x00\x00\x00", 5);  // 16-bit, greyscale, deflate, no filter, no interlace
  chunk(&png, "IHDR", ihdr);
  chunk(&png, "IDAT", std::string(reinterpret_cast<char*>(z), std::size_t(zlen)));
  STBIW_FREE(z);
  chunk(&png, "IEND", "");
  return write_file(path, png, err);
}

bool write_png8(const std::string& path, int width, int height, int channels,
                const uint8_t* pixels, std::string* err) {
  if (width < 1 || height < 1 || pixels == nullptr || (channels != 1 && channels != 3)) {
    *err = path + ": nothing to write";
    return false;
  }
  int len = 0;
  unsigned char* png = stbi_write_png_to_mem(pixels, width * channels, width, height, channels, &len);
  if (png == nullptr) {
    *err = path + ": PNG encode failed";
    return false;
  }
  const bool ok = write_file(path, std::string(reinterpret_cast<char*>(png), std::size_t(len)), err);
  STBIW_FREE(png);
  return ok;
}

}  // namespace hbeo::estimate
