#include "embree_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <limits>

namespace hbeo::data {

EmbreeMesh::EmbreeMesh() { device_ = rtcNewDevice("threads=1"); }

EmbreeMesh::~EmbreeMesh() {
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

bool EmbreeMesh::set_mesh(const Mesh& m, std::string* error) {
  // A failed call leaves no scene (the renderers then draw background only).
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
  scene_ = nullptr;
  RTCDevice dev = static_cast<RTCDevice>(device_);
  if (!dev) {
    *error = "embree: cannot create a device";
    return false;
  }
  if (m.f.empty()) {
    *error = "empty mesh (no triangles)";
    return false;
  }
  for (uint32_t f : m.f)
    if (size_t(f) >= m.num_vertices()) {
      *error = "triangle index out of range";
      return false;
    }
  RTCScene sc = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  // One spare vertex: Embree reads vertex buffers 16 bytes at a time.
  float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.num_vertices() + 1));
  unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.num_triangles()));
  if (!vb || !ib) {
    rtcReleaseGeometry(geom);
    rtcReleaseScene(sc);
    *error = "embree: cannot allocate buffers";
    return false;
  }
  std::copy(m.v.begin(), m.v.end(), vb);
  vb[m.v.size()] = vb[m.v.size() + 1] = vb[m.v.size() + 2] = 0.0f;
  std::copy(m.f.begin(), m.f.end(), ib);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(sc, geom);
  rtcReleaseGeometry(geom);
  rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_MEDIUM);
  rtcCommitScene(sc);
  scene_ = sc;
  return true;
}

bool EmbreeMesh::first_hit(const float org[3], const float dir[3], float* t_hit) const {
  RTCScene sc = static_cast<RTCScene>(scene_);
  if (!sc) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = org[0];
  rh.ray.org_y = org[1];
  rh.ray.org_z = org[2];
  rh.ray.dir_x = dir[0];
  rh.ray.dir_y = dir[1];
  rh.ray.dir_z = dir[2];
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = ~0u;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(sc, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  *t_hit = rh.ray.tfar;
  return true;
}

}  // namespace hbeo::data
