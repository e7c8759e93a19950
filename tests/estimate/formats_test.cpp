// hbeo-estimate's readers (firmware_demo/estimate/io.h) against files written
// by others: 16-bit and 8-bit PNGs from OpenCV's cv::imwrite, PFM and .npy
// bytes written here by hand, ROS camera_info YAML in its three spellings;
// and its own 16-bit PNG writer read back by OpenCV.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include "io.h"

namespace est = hbeo::estimate;

namespace {

std::string tmp(const std::string& name) {
  return "/tmp/hbeo_estimate_formats_" + std::to_string(::getpid()) + "_" + name;
}

void write_bytes(const std::string& path, const std::string& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(b.data(), std::streamsize(b.size()));
}

// A depth pattern with zeros, the extremes and ordinary values.
cv::Mat pattern_u16(int w, int h) {
  cv::Mat m(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint16_t>(y, x) = uint16_t((x * 7919u + y * 104729u) % 65536u);
  m.at<uint16_t>(0, 0) = 0;
  m.at<uint16_t>(0, 1) = 65535;
  m.at<uint16_t>(1, 0) = 1;
  return m;
}

std::string npy(const std::string& descr, bool fortran, int h, int w, const void* data, std::size_t bytes) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': (" + std::to_string(h) + ", " + std::to_string(w) + "), }";
  while ((10 + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string b("\x93NUMPY\x01\x00", 8);
  b += char(dict.size() & 0xff);
  b += char(dict.size() >> 8);
  b += dict;
  b.append(static_cast<const char*>(data), bytes);
  return b;
}

}  // namespace

TEST_CASE("16-bit PNG from cv::imwrite reads back to the same depths") {
  const cv::Mat m = pattern_u16(37, 23);
  const std::string p = tmp("d16.png");
  REQUIRE(cv::imwrite(p, m));
  est::DepthMap d;
  std::string err;
  REQUIRE(est::read_depth(p, 1000.0, &d, &err));
  REQUIRE(d.width == 37);
  REQUIRE(d.height == 23);
  CHECK(d.format == "png16");
  REQUIRE(d.mm.size() == 37u * 23u);  // millimetres go to the runtime as they are
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) {
      const uint16_t v = m.at<uint16_t>(y, x);
      REQUIRE(d.mm[y * 37 + x] == v);
      REQUIRE(d.metres[y * 37 + x] == (v ? float(v / 1000.0) : 0.0f));
    }
  // TUM RGB-D: 5000 units per metre.
  REQUIRE(est::read_depth(p, 5000.0, &d, &err));
  CHECK(d.mm.empty());
  CHECK(d.metres[1] == float(65535 / 5000.0));
  CHECK(d.metres[37] == float(1 / 5000.0));
  std::remove(p.c_str());
}

TEST_CASE("8-bit and colour depth PNGs are refused with their reason") {
  est::DepthMap d;
  std::string err;
  const std::string p8 = tmp("d8.png");
  REQUIRE(cv::imwrite(p8, cv::Mat(8, 8, CV_8UC1, cv::Scalar(100))));
  CHECK_FALSE(est::read_depth(p8, 1000.0, &d, &err));
  CHECK(err.find("8-bit PNG") != std::string::npos);
  const std::string p3 = tmp("d16c3.png");
  REQUIRE(cv::imwrite(p3, cv::Mat(8, 8, CV_16UC3, cv::Scalar(1000, 1000, 1000))));
  CHECK_FALSE(est::read_depth(p3, 1000.0, &d, &err));
  CHECK(err.find("3 channels") != std::string::npos);
  CHECK_FALSE(est::read_depth(p8, 0.0, &d, &err));
  CHECK(err.find("--depth-scale") != std::string::npos);
  std::remove(p8.c_str());
  std::remove(p3.c_str());
}

TEST_CASE("PFM (both byte orders, bottom row first) reads back to the same metres") {
  const int w = 5, h = 3;
  std::vector<float> top_down(w * h);
  for (int i = 0; i < w * h; ++i) top_down[i] = 0.25f + 0.125f * float(i) + 1e-7f * float(i * i);
  top_down[2] = std::numeric_limits<float>::quiet_NaN();
  top_down[3] = -1.0f;
  top_down[4] = std::numeric_limits<float>::infinity();
  for (bool little : {true, false}) {
    std::string b = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n" + (little ? "-1.0" : "1.0") + "\n";
    for (int y = h - 1; y >= 0; --y)
      for (int x = 0; x < w; ++x) {
        uint32_t u;
        std::memcpy(&u, &top_down[y * w + x], 4);
        for (int k = 0; k < 4; ++k) b += char((u >> (8 * (little ? k : 3 - k))) & 0xff);
      }
    const std::string p = tmp(little ? "le.pfm" : "be.pfm");
    write_bytes(p, b);
    est::DepthMap d;
    std::string err;
    REQUIRE(est::read_depth(p, 1000.0, &d, &err));
    REQUIRE(d.width == w);
    REQUIRE(d.height == h);
    CHECK(d.format == "pfm");
    for (int i = 0; i < w * h; ++i) {
      const float want = (i >= 2 && i <= 4) ? 0.0f : top_down[i];  // NaN, negative, Inf: no depth
      REQUIRE(d.metres[i] == want);
    }
    // Truncated data is an error, not a read past the end.
    write_bytes(p, b.substr(0, b.size() - 3));
    CHECK_FALSE(est::read_depth(p, 1000.0, &d, &err));
    CHECK(err.find("truncated") != std::string::npos);
    std::remove(p.c_str());
  }
}

TEST_CASE(".npy float32, float64, uint16 and Fortran order read back to the same values") {
  const int w = 4, h = 3;
  std::vector<float> f32(w * h);
  std::vector<double> f64(w * h);
  std::vector<uint16_t> u16(w * h);
  for (int i = 0; i < w * h; ++i) {
    f32[i] = 0.5f + 0.0371f * float(i);
    f64[i] = 0.5 + 0.0371 * i;
    u16[i] = uint16_t(500 + 37 * i);
  }
  f32[5] = 0.0f;
  est::DepthMap d;
  std::string err;
  const std::string p = tmp("d.npy");

  write_bytes(p, npy("<f4", false, h, w, f32.data(), f32.size() * 4));
  REQUIRE(est::read_depth(p, 1000.0, &d, &err));
  REQUIRE(d.width == w);
  REQUIRE(d.height == h);
  CHECK(d.format == "npy");
  for (int i = 0; i < w * h; ++i) REQUIRE(d.metres[i] == f32[i]);

  write_bytes(p, npy("<f8", false, h, w, f64.data(), f64.size() * 8));
  REQUIRE(est::read_depth(p, 1000.0, &d, &err));
  for (int i = 0; i < w * h; ++i) REQUIRE(d.metres[i] == float(f64[i]));

  write_bytes(p, npy("<u2", false, h, w, u16.data(), u16.size() * 2));
  REQUIRE(est::read_depth(p, 5000.0, &d, &err));
  for (int i = 0; i < w * h; ++i) REQUIRE(d.metres[i] == float(u16[i] / 5000.0));

  std::vector<float> col(w * h);  // column-major copy
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) col[x * h + y] = f32[y * w + x];
  write_bytes(p, npy("<f4", true, h, w, col.data(), col.size() * 4));
  REQUIRE(est::read_depth(p, 1000.0, &d, &err));
  for (int i = 0; i < w * h; ++i) REQUIRE(d.metres[i] == f32[i]);

  write_bytes(p, npy("<i8", false, h, w, f64.data(), f64.size() * 8));
  CHECK_FALSE(est::read_depth(p, 1000.0, &d, &err));
  CHECK(err.find("dtype") != std::string::npos);
  write_bytes(p, npy("<f4", false, h, w, f32.data(), f32.size() * 4 - 1));
  CHECK_FALSE(est::read_depth(p, 1000.0, &d, &err));
  CHECK(err.find("truncated") != std::string::npos);
  std::remove(p.c_str());
}

TEST_CASE("mask PNGs: any non-zero colour is object, in 8 or 16 bits, grey or colour") {
  cv::Mat g(4, 6, CV_8UC1, cv::Scalar(0));
  g.at<uint8_t>(1, 2) = 1;
  g.at<uint8_t>(2, 3) = 255;
  cv::Mat c(4, 6, CV_8UC3, cv::Scalar(0, 0, 0));
  c.at<cv::Vec3b>(1, 2) = cv::Vec3b(0, 0, 7);  // only one channel set
  c.at<cv::Vec3b>(2, 3) = cv::Vec3b(255, 255, 255);
  cv::Mat g16(4, 6, CV_16UC1, cv::Scalar(0));
  g16.at<uint16_t>(1, 2) = 1;
  g16.at<uint16_t>(2, 3) = 65535;
  for (const cv::Mat* m : {&g, &c, &g16}) {
    const std::string p = tmp("mask.png");
    REQUIRE(cv::imwrite(p, *m));
    int w = 0, h = 0;
    std::vector<uint8_t> mask;
    std::string err;
    REQUIRE(est::read_mask(p, &w, &h, &mask, &err));
    REQUIRE(w == 6);
    REQUIRE(h == 4);
    int n = 0;
    for (uint8_t v : mask) n += v;
    CHECK(n == 2);
    CHECK(mask[1 * 6 + 2] == 1);
    CHECK(mask[2 * 6 + 3] == 1);
    std::remove(p.c_str());
  }
}

TEST_CASE("hbeo-estimate's own 16-bit PNG writer is read back by OpenCV") {
  const cv::Mat m = pattern_u16(41, 17);
  std::vector<uint16_t> px(41 * 17);
  for (int y = 0; y < 17; ++y)
    for (int x = 0; x < 41; ++x) px[y * 41 + x] = m.at<uint16_t>(y, x);
  const std::string p = tmp("own16.png");
  std::string err;
  REQUIRE(est::write_png16(p, 41, 17, px.data(), &err));
  const cv::Mat back = cv::imread(p, cv::IMREAD_UNCHANGED);
  REQUIRE(back.type() == CV_16UC1);
  REQUIRE(back.cols == 41);
  REQUIRE(back.rows == 17);
  CHECK(cv::countNonZero(back != m) == 0);
  std::remove(p.c_str());
}

TEST_CASE("camera_info YAML: ROS 1 echo, ROS 2 block lists, camera_calibration_parsers") {
  est::CameraInfo ci;
  std::string err;
  REQUIRE(est::parse_camera_info("header:\n  frame_id: cam\nheight: 480\nwidth: 640\n"
                                 "D: [0.1, -0.2, 0, 0, 0]\nK: [525.5, 0.0, 319.5, 0.0, 526.0, 239.25, 0.0, 0.0, 1.0]\n"
                                 "R: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n",
                                 &ci, &err));
  CHECK(ci.fx == 525.5);
  CHECK(ci.fy == 526.0);
  CHECK(ci.cx == 319.5);
  CHECK(ci.cy == 239.25);
  CHECK(ci.width == 640);
  CHECK(ci.height == 480);
  REQUIRE(est::parse_camera_info("height: 720\nwidth: 1280\nd:\n- 0.0\nk:\n- 910.0\n- 0.0\n- 640.5\n- 0.0\n"
                                 "- 911.0\n- 360.5\n- 0.0\n- 0.0\n- 1.0\n",
                                 &ci, &err));
  CHECK(ci.fx == 910.0);
  CHECK(ci.fy == 911.0);
  CHECK(ci.cx == 640.5);
  CHECK(ci.cy == 360.5);
  CHECK(ci.width == 1280);
  REQUIRE(est::parse_camera_info("image_width: 320\nimage_height: 240\ncamera_name: depth\ncamera_matrix:\n"
                                 "  rows: 3\n  cols: 3\n  data: [262.5, 0, 159.5, 0, 262.5, 119.5, 0, 0, 1]\n",
                                 &ci, &err));
  CHECK(ci.fx == 262.5);
  CHECK(ci.cy == 119.5);
  CHECK(ci.width == 320);
  CHECK(ci.height == 240);
  CHECK_FALSE(est::parse_camera_info("width: 640\nheight: 480\n", &ci, &err));
  CHECK(err.find("K") != std::string::npos);
  CHECK_FALSE(est::parse_camera_info("K: [525, 0, 319.5]\nR: [1, 0, 0]\n", &ci, &err));
}
