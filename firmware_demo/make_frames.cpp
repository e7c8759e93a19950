// hbeo-make-frames: writes the demo's sample frames (frame.h) from procedural
// shapes (so no mesh licence is involved): each shape is voxelised at 64^3 in
// the object frame of DESIGN.md (+X front, +Y up, fits [-0.5, 0.5]^3) and
// rendered with the project's pinhole raycaster at 640x480, fx = fy = 525.
//   hbeo-make-frames OUT_DIR
// Deterministic: the same files on every run.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "frame.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"

namespace {

namespace k = hbeo::kernels;
constexpr int G = 64;

struct Box {
  float lo[3], hi[3];
};
struct Cyl {  // axis-aligned cylinder along `axis`
  int axis;
  float c[3];
  float r, half;
};

struct Shape {
  std::vector<Box> boxes;
  std::vector<Cyl> cyls;
};

bool inside(const Shape& s, const float p[3]) {
  for (const Box& b : s.boxes)
    if (p[0] >= b.lo[0] && p[0] <= b.hi[0] && p[1] >= b.lo[1] && p[1] <= b.hi[1] &&
        p[2] >= b.lo[2] && p[2] <= b.hi[2])
      return true;
  for (const Cyl& c : s.cyls) {
    int a = c.axis, u = (a + 1) % 3, v = (a + 2) % 3;
    float du = p[u] - c.c[u], dv = p[v] - c.c[v], da = p[a] - c.c[a];
    if (du * du + dv * dv <= c.r * c.r && da >= -c.half && da <= c.half) return true;
  }
  return false;
}

Shape car() {
  Shape s;
  s.boxes.push_back({{-0.5f, -0.12f, -0.2f}, {0.5f, 0.05f, 0.2f}});     // body
  s.boxes.push_back({{-0.25f, 0.05f, -0.17f}, {0.2f, 0.2f, 0.17f}});    // cabin
  for (float x : {-0.3f, 0.3f})
    for (float z : {-0.2f, 0.2f}) s.cyls.push_back({2, {x, -0.14f, z}, 0.09f, 0.04f});
  return s;
}

Shape airplane() {
  Shape s;
  s.cyls.push_back({0, {0.0f, 0.0f, 0.0f}, 0.07f, 0.5f});                // fuselage
  s.boxes.push_back({{-0.08f, -0.02f, -0.48f}, {0.1f, 0.02f, 0.48f}});  // wings
  s.boxes.push_back({{-0.5f, -0.01f, -0.15f}, {-0.4f, 0.01f, 0.15f}});  // tailplane
  s.boxes.push_back({{-0.5f, 0.0f, -0.01f}, {-0.4f, 0.2f, 0.01f}});     // fin
  return s;
}

Shape sofa() {
  Shape s;
  s.boxes.push_back({{-0.2f, -0.2f, -0.5f}, {0.25f, 0.0f, 0.5f}});      // seat
  s.boxes.push_back({{-0.25f, -0.2f, -0.5f}, {-0.1f, 0.25f, 0.5f}});    // back
  for (float z : {-0.5f, 0.4f}) s.boxes.push_back({{-0.25f, -0.2f, z}, {0.25f, 0.1f, z + 0.1f}});
  return s;
}

Shape chair() {
  Shape s;
  s.boxes.push_back({{-0.22f, -0.02f, -0.22f}, {0.22f, 0.03f, 0.22f}});  // seat
  s.boxes.push_back({{-0.22f, 0.03f, -0.22f}, {-0.17f, 0.5f, 0.22f}});   // back
  for (float x : {-0.2f, 0.17f})
    for (float z : {-0.2f, 0.17f}) s.boxes.push_back({{x, -0.5f, z}, {x + 0.03f, -0.02f, z + 0.03f}});
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::strcmp(argv[1], "--help") == 0) {
    std::fprintf(stderr, "usage: hbeo-make-frames OUT_DIR\n");
    return 2;
  }
  const std::string out = argv[1];
  struct Spec {
    const char* name;
    uint32_t class_id;
    Shape shape;
    float r[3];   // object -> camera, applied after the camera flip below
    float t[3];
  };
  std::vector<Spec> specs = {
      {"car_az40_el20", 0, car(), {0.35f, 0.7f, 0.05f}, {0.05f, 0.02f, 1.6f}},
      {"airplane_az120_el30", 1, airplane(), {0.5f, 2.1f, -0.1f}, {-0.1f, 0.05f, 2.0f}},
      {"sofa_az300_el15", 2, sofa(), {0.26f, -1.05f, 0.08f}, {0.12f, -0.04f, 1.8f}},
      {"chair_az200_el25", 3, chair(), {0.44f, 3.49f - 6.2832f, -0.06f}, {-0.08f, 0.0f, 1.5f}},
  };
  // Object +Y up -> camera -Y (image up); object +Z -> camera -Z.
  const float flip[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  static uint8_t occ[G * G * G];
  static k::VoxelGrid grid;
  constexpr int W = 640, H = 480;
  static float depth[W * H];
  static uint8_t sil[W * H];
  const k::Intrinsics K{525.0f, 525.0f, 319.5f, 239.5f};
  for (const Spec& sp : specs) {
    for (int z = 0; z < G; ++z)
      for (int y = 0; y < G; ++y)
        for (int x = 0; x < G; ++x) {
          float p[3] = {(x + 0.5f) / G - 0.5f, (y + 0.5f) / G - 0.5f, (z + 0.5f) / G - 0.5f};
          occ[(z * G + y) * G + x] = inside(sp.shape, p) ? 1 : 0;
        }
    if (k::voxel_grid_build_u8(occ, G, &grid) != hbeo::Status::kOk) return 1;
    float Rv[9], R[9];
    k::so3_exp(sp.r, Rv);
    k::so3_mul(flip, Rv, R);
    const float scale = 0.6f;
    if (k::raycast_pinhole(grid, R, sp.t, scale, K, W, H, depth, sil) != hbeo::Status::kOk) return 1;
    int x0 = W, y0 = H, x1 = -1, y1 = -1;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (sil[y * W + x]) {
          x0 = std::min(x0, x); x1 = std::max(x1, x);
          y0 = std::min(y0, y); y1 = std::max(y1, y);
        }
    if (x1 < 0) return 1;
    // One background pixel of border around the object.
    x0 = std::max(0, x0 - 1); y0 = std::max(0, y0 - 1);
    x1 = std::min(W - 1, x1 + 1); y1 = std::min(H - 1, y1 + 1);
    hbeo::demo::FrameHeader h{};
    h.width = W; h.height = H; h.class_id = sp.class_id;
    h.fx = K.fx; h.fy = K.fy; h.cx = K.cx; h.cy = K.cy;
    std::memcpy(h.R_gt, R, sizeof R);
    std::memcpy(h.t_gt, sp.t, sizeof sp.t);
    h.scale = scale;
    h.roi[0] = x0; h.roi[1] = y0; h.roi[2] = x1 - x0 + 1; h.roi[3] = y1 - y0 + 1;
    std::snprintf(h.name, sizeof h.name, "%s", sp.name);
    const std::string path = out + "/" + sp.name + ".hbf";
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) { std::fprintf(stderr, "hbeo-make-frames: cannot write %s\n", path.c_str()); return 1; }
    std::fwrite(hbeo::demo::kFrameMagic, 1, 8, f);
    std::fwrite(&h, sizeof h, 1, f);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        float d = depth[y * W + x];
        uint16_t mm = sil[y * W + x] ? uint16_t(d * 1000.0f + 0.5f) : 0;
        std::fwrite(&mm, 2, 1, f);
      }
    for (int y = y0; y <= y1; ++y) std::fwrite(&sil[y * W + x0], 1, x1 - x0 + 1, f);
    std::fclose(f);
    std::printf("hbeo-make-frames: %s (%dx%d roi)\n", path.c_str(), x1 - x0 + 1, y1 - y0 + 1);
  }
  return 0;
}
