// Orthographic depth rendering of triangle meshes with Embree, the training
// view distribution (paper footnote: azimuth and elevation over their full
// range, roll ~ N(0, sigma) with 99 % of the mass inside +-25 degrees), and
// the pose -> axis-angle conversion stored in the dataset.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "embree_scene.h"
#include "mesh.h"

namespace hbeo::data {

constexpr double kPi = 3.14159265358979323846;
// 99 % of a normal's mass lies within +-2.5758 sigma.
constexpr double kRollSigma = 25.0 / 2.5758293035489 * kPi / 180.0;

struct ViewAngles {
  double azimuth, elevation, roll;  // radians
};

// R = Rz(roll) * Rx(elevation) * B * Ry(azimuth), object -> camera.
// B = [[0,0,-1],[0,-1,0],[-1,0,0]] looks at the object's front: object +X
// towards the camera (-Z_cam), object +Y up in the image (-Y_cam), object +Z
// to the image left. Ry(a) turns the object about its up axis; Rx(e) > 0
// lifts the camera above the object (its top comes into view); Rz rolls the
// image about the optical axis.
std::array<double, 9> view_rotation(const ViewAngles& a);
// |r| in [0, pi]; r = axis * angle (Rodrigues), robust near 0 and pi.
void axis_angle_from_rotation(const std::array<double, 9>& R, float r[3]);

// SplitMix64: per-object seeds make the dataset independent of thread scheduling.
struct SplitMix {
  uint64_t s;
  uint64_t next();
  double uniform();  // [0, 1)
};
// Azimuth ~ U[0, 2pi); elevation = asin(U[-1, 1]) so view directions are
// uniform on the sphere (the full range of elevations); roll ~ N(0, kRollSigma).
ViewAngles sample_view(SplitMix* rng);

class OrthoRenderer {
 public:
  bool set_mesh(const Mesh& m, std::string* error) { return mesh_.set_mesh(m, error); }
  // res x res pixels over a window [-window/2, window/2]^2 of camera x/y
  // (object units). depth = camera z of the first hit + kDepthOffset (> 0);
  // mask 1 on hits. Camera at z = -kEyeDistance looking along +Z.
  void render(const std::array<double, 9>& R, int res, double window, float* depth,
              uint8_t* mask) const;
  static constexpr double kEyeDistance = 2.0;
  static constexpr double kDepthOffset = 3.0;

 private:
  EmbreeMesh mesh_;
};

}  // namespace hbeo::data
