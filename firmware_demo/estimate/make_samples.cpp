// hbeo-make-estimate-samples: writes hbeo-estimate's sample inputs
// (samples/): a procedural car (the firmware demo's shape, no mesh licence
// involved) voxelised at 64^3 in the object frame of DESIGN.md (+X front, +Y
// up, [-0.5, 0.5]^3), rendered with the project's pinhole raycaster
// (kernels::raycast_pinhole) at 640x480, fx = fy = 525, in front of a slanted
// wall, as a sensor would give it:
//   car_depth.png     16-bit depth, millimetres (0 = no return)
//   car_mask.png      8-bit mask, 255 = car
//   camera_info.yaml  ROS camera_info (K in the OpenCV convention)
// The pose is R = Rz(roll) Rx(elevation) B Ry(azimuth) (training/data/render.h),
// so the evaluation's azimuth / elevation read it back.
//   hbeo-make-estimate-samples OUT_DIR [--az DEG] [--el DEG] [--roll DEG]
// Deterministic: the same files on every run.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"
#include "io.h"

namespace {

namespace k = hbeo::kernels;
constexpr int G = 64;
constexpr double kPi = 3.14159265358979323846;

struct Box {
  float lo[3], hi[3];
};
struct Cyl {  // along `axis`
  int axis;
  float c[3];
  float r, half;
};

// The firmware demo's procedural car (firmware_demo/make_frames.cpp).
bool inside_car(const float p[3]) {
  static const Box boxes[] = {{{-0.5f, -0.12f, -0.2f}, {0.5f, 0.05f, 0.2f}},     // body
                              {{-0.25f, 0.05f, -0.17f}, {0.2f, 0.2f, 0.17f}}};   // cabin
  for (const Box& b : boxes)
    if (p[0] >= b.lo[0] && p[0] <= b.hi[0] && p[1] >= b.lo[1] && p[1] <= b.hi[1] && p[2] >= b.lo[2] &&
        p[2] <= b.hi[2])
      return true;
  for (float x : {-0.3f, 0.3f})
    for (float z : {-0.2f, 0.2f}) {
      const Cyl c{2, {x, -0.14f, z}, 0.09f, 0.04f};  // wheels
      const float du = p[0] - c.c[0], dv = p[1] - c.c[1], da = p[2] - c.c[2];
      if (du * du + dv * dv <= c.r * c.r && da >= -c.half && da <= c.half) return true;
    }
  return false;
}

void mul3(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

// training/data/render.cpp view_rotation, object -> camera.
void view_rotation(double az, double el, double roll, float R[9]) {
  const double ca = std::cos(az), sa = std::sin(az), ce = std::cos(el), se = std::sin(el), cr = std::cos(roll),
               sr = std::sin(roll);
  const double Ry[9] = {ca, 0, sa, 0, 1, 0, -sa, 0, ca};
  const double B[9] = {0, 0, -1, 0, -1, 0, -1, 0, 0};
  const double Rx[9] = {1, 0, 0, 0, ce, -se, 0, se, ce};
  const double Rz[9] = {cr, -sr, 0, sr, cr, 0, 0, 0, 1};
  double t1[9], t2[9], t3[9];
  mul3(B, Ry, t1);
  mul3(Rx, t1, t2);
  mul3(Rz, t2, t3);
  for (int i = 0; i < 9; ++i) R[i] = float(t3[i]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0) {
    std::fprintf(stderr, "usage: hbeo-make-estimate-samples OUT_DIR [--az DEG] [--el DEG] [--roll DEG]\n");
    return 2;
  }
  const std::string out = argv[1];
  double az = 35, el = 20, roll = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const double v = std::atof(argv[i + 1]);
    if (std::strcmp(argv[i], "--az") == 0) az = v;
    else if (std::strcmp(argv[i], "--el") == 0) el = v;
    else if (std::strcmp(argv[i], "--roll") == 0) roll = v;
    else {
      std::fprintf(stderr, "hbeo-make-estimate-samples: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  static uint8_t occ[G * G * G];
  for (int z = 0; z < G; ++z)
    for (int y = 0; y < G; ++y)
      for (int x = 0; x < G; ++x) {
        const float p[3] = {(x + 0.5f) / G - 0.5f, (y + 0.5f) / G - 0.5f, (z + 0.5f) / G - 0.5f};
        occ[(z * G + y) * G + x] = inside_car(p) ? 1 : 0;
      }
  static k::VoxelGrid grid;
  if (k::voxel_grid_build_u8(occ, G, &grid) != hbeo::Status::kOk) return 1;

  constexpr int W = 640, H = 480;
  // Pixel-edge principal point (adapter.h): the OpenCV / ROS cx = 319.5.
  const k::Intrinsics K{525.0f, 525.0f, 320.0f, 240.0f};
  float R[9];
  view_rotation(az * kPi / 180, el * kPi / 180, roll * kPi / 180, R);
  const float t[3] = {0.06f, 0.03f, 1.5f};  // metres
  const float scale = 0.6f;                 // object units -> metres (a 60 cm model car)
  static float depth[W * H];
  static uint8_t sil[W * H];
  if (k::raycast_pinhole(grid, R, t, scale, K, W, H, depth, sil) != hbeo::Status::kOk) return 1;

  std::vector<uint16_t> mm(std::size_t(W) * H);
  std::vector<uint8_t> mask(std::size_t(W) * H);
  int n = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = std::size_t(v) * W + u;
      // A wall 2.6 m away at the centre, turned 20 degrees about the vertical.
      const double xr = (u + 0.5 - K.cx) / K.fx;
      const double wall = 2.6 / (1.0 - 0.36 * xr);
      const double d = sil[i] ? depth[i] : wall;
      mm[i] = uint16_t(std::lround(d * 1000.0));
      mask[i] = sil[i] ? 255 : 0;
      n += sil[i];
    }
  std::string err;
  if (!hbeo::estimate::write_png16(out + "/car_depth.png", W, H, mm.data(), &err) ||
      !hbeo::estimate::write_png8(out + "/car_mask.png", W, H, 1, mask.data(), &err)) {
    std::fprintf(stderr, "hbeo-make-estimate-samples: %s\n", err.c_str());
    return 1;
  }
  const std::string yaml = out + "/camera_info.yaml";
  std::FILE* f = std::fopen(yaml.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "hbeo-make-estimate-samples: cannot write %s\n", yaml.c_str());
    return 1;
  }
  std::fprintf(f,
               "# ROS sensor_msgs/CameraInfo of the sample frames (hbeo-make-estimate-samples)\n"
               "header:\n  frame_id: \"camera_depth_optical_frame\"\n"
               "height: %d\nwidth: %d\ndistortion_model: \"plumb_bob\"\n"
               "D: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
               "K: [%.1f, 0.0, %.1f, 0.0, %.1f, %.1f, 0.0, 0.0, 1.0]\n"
               "R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
               "P: [%.1f, 0.0, %.1f, 0.0, 0.0, %.1f, %.1f, 0.0, 0.0, 0.0, 1.0, 0.0]\n",
               H, W, K.fx, K.cx - 0.5f, K.fy, K.cy - 0.5f, K.fx, K.cx - 0.5f, K.fy, K.cy - 0.5f);
  std::fclose(f);
  float r[3];
  k::so3_log(R, r);
  std::printf("hbeo-make-estimate-samples: %s: car, azimuth %.1f, elevation %.1f, roll %.1f deg, "
              "axis-angle (%.6f, %.6f, %.6f), t (%.2f, %.2f, %.2f) m, %d object pixels\n",
              out.c_str(), az, el, roll, r[0], r[1], r[2], t[0], t[1], t[2], n);
  std::printf("R = [%.6f %.6f %.6f; %.6f %.6f %.6f; %.6f %.6f %.6f]\n", R[0], R[1], R[2], R[3], R[4], R[5], R[6],
              R[7], R[8]);
  return 0;
}
