// hbeo-estimate's file formats (host only): depth images (16-bit PNG in
// depth units, 32-bit float metres as PFM or .npy), masks (any PNG, non-zero
// = object), ROS camera_info YAML, and the PNG writers of the picture and the
// sample generator. Every reader returns false with a one-line *err, never
// throws on bad input.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace hbeo::estimate {

struct DepthMap {
  int width = 0, height = 0;
  // Metres, row-major; 0 where the file holds no valid depth (0, NaN, Inf,
  // negative).
  std::vector<float> metres;
  // A 16-bit PNG read with depth_scale == 1000: the file's own millimetres,
  // handed to the runtime as DepthImage::depth_mm (the firmware's path).
  std::vector<uint16_t> mm;
  std::string format;  // "png16", "pfm", "npy"
};

// Format by content: PNG (must be 16-bit, one channel; value / depth_scale
// metres), PFM ("Pf", one channel, metres) or .npy (float32/float64 metres,
// or uint16 / depth_scale; shape (H, W) or (H, W, 1)).
bool read_depth(const std::string& path, double depth_scale, DepthMap* out, std::string* err);

// Any PNG (8/16-bit, grey, grey+alpha, RGB, RGBA): a pixel is object where a
// colour channel is non-zero. *mask holds 1/0.
bool read_mask(const std::string& path, int* width, int* height, std::vector<uint8_t>* mask,
               std::string* err);

// ROS camera_info YAML, either as `rostopic echo` / ROS 2 prints it
// (width, height, K: [9 numbers] or k:) or as camera_calibration_parsers
// writes it (image_width, image_height, camera_matrix: data: [9 numbers]).
// Intrinsics in the OpenCV / ROS convention (pixel centres at integers).
struct CameraInfo {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;  // 0: not given
};
bool read_camera_info(const std::string& path, CameraInfo* out, std::string* err);
bool parse_camera_info(const std::string& text, CameraInfo* out, std::string* err);

// 16-bit greyscale PNG (zlib-compressed rows, big-endian samples).
bool write_png16(const std::string& path, int width, int height, const uint16_t* pixels,
                 std::string* err);
// 8-bit PNG, channels 1 (grey) or 3 (RGB).
bool write_png8(const std::string& path, int width, int height, int channels,
                const uint8_t* pixels, std::string* err);

}  // namespace hbeo::estimate
