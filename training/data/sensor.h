// The sensor track: a test object at its metric size in front of a 640x480
// pinhole depth camera (fx = fy = 525), placed so it fills a given fraction
// of the image height, centred or off-centre; depth noise growing with the
// square of the distance, millimetre quantisation, a jittered mask border.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hbeo/kernels/adapter.h"
#include "mesh.h"
#include "render.h"

namespace hbeo::data {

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
  bool set_mesh(const Mesh& m, std::string* error);
  void render(const SensorParams& p, const double R[9], const double t[3], float* depth_m,
              uint8_t* mask) const;

 private:
  EmbreeMesh mesh_;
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
bool place_object(const SensorParams& p, const Mesh& metric_mesh, const double R[9],
                  SplitMix* rng, Placement* out);

// Image buffers of one sensor view (clean render, noisy millimetre depth and
// mask), sized for the params' image.
struct SensorBuffers {
  std::vector<float> depth;
  std::vector<uint8_t> mask, noisy_mask;
  std::vector<uint16_t> depth_mm;
  void resize(const SensorParams& p);
};

struct SensorView {
  Placement placement;
  double fill = 0;               // mask bounding-box height / image height
  const char* reject = nullptr;  // why the draw gave no view (null when it did)
};

// One sensor view end to end: place the mesh (scaled by `scale` metres per
// mesh unit; scale 1 renders the mesh as given), render, keep it only if the
// mask stays border_px inside the image, apply the noise model with
// noise_seed, run the input adapter on the noisy millimetre image (the crop
// the runtime would see). The placement draws come from rng. False with
// out->reject when the draw gave no view; the caller draws again.
bool sensor_view(const SensorParams& p, const PinholeRenderer& ren, const Mesh& mesh,
                 const double R[9], double scale, SplitMix* rng, uint64_t noise_seed,
                 SensorBuffers* buf, const kernels::AdapterParams& ap, float* crop,
                 uint8_t* crop_mask, kernels::AdapterInfo* info, SensorView* out,
                 bool rectify = false);

// The pose in the crop's virtual camera, ray_R^T R (adapter.h: pose in the
// real camera = ray_R * pose in the crop): the label of a sensor view.
std::array<double, 9> crop_frame_rotation(const float ray_R[9], const std::array<double, 9>& R);

// The camera of the sensor params, as the adapter takes it.
kernels::Camera sensor_camera(const SensorParams& p);

}  // namespace hbeo::data
