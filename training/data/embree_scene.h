// One triangle mesh as an Embree scene on a one-thread device (so the BVH,
// and every hit, is the same on every run), and the one ray query both
// renderers (render.h orthographic, sensor.h pinhole) make of it.
#pragma once
#include <string>

#include "mesh.h"

namespace hbeo::data {

class EmbreeMesh {
 public:
  EmbreeMesh();
  ~EmbreeMesh();
  EmbreeMesh(const EmbreeMesh&) = delete;
  EmbreeMesh& operator=(const EmbreeMesh&) = delete;
  // Replaces the scene; errors: no device, no triangles, an index out of range.
  bool set_mesh(const Mesh& m, std::string* error);
  void* scene() const { return scene_; }  // RTCScene, null before set_mesh
  // The first hit of the ray org + t dir, t in [0, inf): true with its t in
  // *t_hit; false on a miss or when there is no scene.
  bool first_hit(const float org[3], const float dir[3], float* t_hit) const;

 private:
  void* device_ = nullptr;
  void* scene_ = nullptr;
};

}  // namespace hbeo::data
