#include "render.h"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace hbeo::data {
namespace {

std::array<double, 9> mul(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return c;
}

}  // namespace

std::array<double, 9> view_rotation(const ViewAngles& a) {
  const double ca = std::cos(a.azimuth), sa = std::sin(a.azimuth);
  const double ce = std::cos(a.elevation), se = std::sin(a.elevation);
  const double cr = std::cos(a.roll), sr = std::sin(a.roll);
  const std::array<double, 9> Ry{ca, 0, sa, 0, 1, 0, -sa, 0, ca};
  const std::array<double, 9> B{0, 0, -1, 0, -1, 0, -1, 0, 0};
  const std::array<double, 9> Rx{1, 0, 0, 0, ce, -se, 0, se, ce};
  const std::array<double, 9> Rz{cr, -sr, 0, sr, cr, 0, 0, 0, 1};
  return mul(Rz, mul(Rx, mul(B, Ry)));
}

void axis_angle_from_rotation(const std::array<double, 9>& R, float r[3]) {
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R[3 * i + j];
  const Eigen::AngleAxisd aa(M);  // angle in [0, pi]
  const Eigen::Vector3d v = aa.axis() * aa.angle();
  for (int k = 0; k < 3; ++k) r[k] = float(v[k]);
}

uint64_t SplitMix::next() {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SplitMix::uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }

ViewAngles sample_view(SplitMix* rng) {
  ViewAngles a;
  a.azimuth = 2.0 * kPi * rng->uniform();
  a.elevation = std::asin(2.0 * rng->uniform() - 1.0);
  // Box-Muller; 1 - u keeps the log argument in (0, 1].
  const double u1 = 1.0 - rng->uniform(), u2 = rng->uniform();
  a.roll = kRollSigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  return a;
}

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

void OrthoRenderer::render(const std::array<double, 9>& R, int res, double window, float* depth,
                           uint8_t* mask) const {
  RTCScene sc = static_cast<RTCScene>(mesh_.scene());
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  // Object-frame ray direction = R^T e_z; origins = R^T (x, y, -eye).
  const double dx = R[6], dy = R[7], dz = R[8];
  for (int v = 0; v < res; ++v)
    for (int u = 0; u < res; ++u) {
      const double cx = ((u + 0.5) / res - 0.5) * window;
      const double cy = ((v + 0.5) / res - 0.5) * window;
      const double cz = -kEyeDistance;
      RTCRayHit rh;
      rh.ray.org_x = float(R[0] * cx + R[3] * cy + R[6] * cz);
      rh.ray.org_y = float(R[1] * cx + R[4] * cy + R[7] * cz);
      rh.ray.org_z = float(R[2] * cx + R[5] * cy + R[8] * cz);
      rh.ray.dir_x = float(dx);
      rh.ray.dir_y = float(dy);
      rh.ray.dir_z = float(dz);
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = ~0u;
      rh.ray.flags = 0;
      rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      if (sc) rtcIntersect1(sc, &ctx, &rh);
      const size_t i = size_t(v) * res + u;
      if (sc && rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        mask[i] = 1;
        depth[i] = float(double(rh.ray.tfar) - kEyeDistance + kDepthOffset);
      } else {
        mask[i] = 0;
        depth[i] = 0.0f;
      }
    }
}

}  // namespace hbeo::data
