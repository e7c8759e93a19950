// The sensor track: a test object at its metric size in front of a 640x480
// pinhole depth camera (fx = fy = 525), placed so it fills a given fraction
// of the image height, centred or off-centre; depth noise growing with the
// square of the distance, millimetre quantisation, a jittered mask border.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh.h"
#include "render.h"

namespace hbeo::eval {

struct SensorParams {
  int width = 640, height = 480;
  // Pixel-edge convention of the adapter (adapter.h): pixel u spans [u, u+1).
  double fx = 525, fy = 525, cx = 320, cy = 240;
  double fill_lo = 0.3, fill_hi = 0.8;  // object height / image height
  double off_centre_fraction = 0.5;     // share of views placed off-centre
  double noise_mm_per_m2 = 1.5;         // sigma = k z^2 (z in metres, sigma in mm)
  double jitter_prob = 0.5;             // per border pixel: flipped with this probability
  double max_range_m = 10.0;            // object centre farther than this: rejected (sensor range)
  int border_px = 4;                    // the mask must stay this far inside the image
};

// Noise model, a pure function of (seed, pixel): depth_mm = round(1000 z +
// N(0, 1) * k z^2), clamped to 1..65535; the mask border is eroded or dilated
// pixel by pixel (decided on the clean mask, so flips do not cascade); a
// dilated pixel takes the depth of its first masked 4-neighbour (left, right,
// up, down). Outside the noisy mask depth_mm is 0.
void apply_sensor_noise(const SensorParams& p, const float* depth_m, const uint8_t* mask,
                        uint64_t seed, uint16_t* depth_mm, uint8_t* mask_out);

// Pinhole depth rendering with Embree: depth = camera z of the first hit,
// p_cam = R p_obj + t (metres). Pixels outside the projected bounding box of
// the mesh are left as background.
class PinholeRenderer {
 public:
  PinholeRenderer();
  ~PinholeRenderer();
  PinholeRenderer(const PinholeRenderer&) = delete;
  PinholeRenderer& operator=(const PinholeRenderer&) = delete;
  bool set_mesh(const data::Mesh& m, std::string* error);
  void render(const SensorParams& p, const double R[9], const double t[3], float* depth_m,
              uint8_t* mask) const;

 private:
  void* device_ = nullptr;
  void* scene_ = nullptr;
  std::vector<float> v_;  // vertices, for the projected bounding box
};

struct Placement {
  double t[3];
  double fill_target;  // sampled fraction of the image height
  bool off_centre;
};

// Distance from the object's camera-frame height extent (fill = fy * H / z /
// height, pushed back until the width fits too), centre either the principal
// point or uniform where the extents stay inside the image. False when the
// object cannot be seen within max_range_m at the lowest fill.
bool place_object(const SensorParams& p, const data::Mesh& metric_mesh, const double R[9],
                  data::SplitMix* rng, Placement* out);

}  // namespace hbeo::eval
