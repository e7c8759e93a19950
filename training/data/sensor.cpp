#include "sensor.h"

#include <algorithm>
#include <cmath>

#include "hbeo/kernels/rng.h"

namespace hbeo::data {

namespace {
constexpr uint32_t kStreamJitter = 0x51;  // Philox streams of the noise model
constexpr uint32_t kStreamDepth = 0x52;
}  // namespace

void apply_sensor_noise(const SensorParams& p, const float* depth_m, const uint8_t* mask,
                        uint64_t seed, uint16_t* depth_mm, uint8_t* mask_out) {
  const int W = p.width, H = p.height;
  auto in = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < H && mask[y * W + x]; };
  const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int i = y * W + x;
      const bool m = mask[i] != 0;
      int first = -1;  // first 4-neighbour whose mask differs
      for (int k = 0; k < 4 && first < 0; ++k)
        if (in(x + dx[k], y + dy[k]) != m) first = k;
      bool out = m;
      float z = m ? depth_m[i] : 0.0f;
      if (first >= 0) {
        const kernels::Philox4 b = kernels::rng_bits(seed, kStreamJitter, uint64_t(i));
        if (kernels::rng_uniform01(b.v[0]) < p.jitter_prob) {
          out = !m;
          if (out) {  // dilated: depth of the first masked neighbour
            for (int k = 0; k < 4; ++k)
              if (in(x + dx[k], y + dy[k])) {
                z = depth_m[(y + dy[k]) * W + x + dx[k]];
                break;
              }
          }
        }
      }
      mask_out[i] = out ? 1 : 0;
      depth_mm[i] = 0;
      if (!out) continue;
      float g[2];
      kernels::rng_normal2(seed, kStreamDepth, uint64_t(i), g);
      const double sigma_mm = p.noise_mm_per_m2 * double(z) * double(z);
      const double mm = std::nearbyint(1000.0 * double(z) + double(g[0]) * sigma_mm);
      depth_mm[i] = uint16_t(std::min(65535.0, std::max(1.0, mm)));
    }
}

bool PinholeRenderer::set_mesh(const Mesh& m, std::string* error) {
  if (!mesh_.set_mesh(m, error)) return false;
  v_ = m.v;
  return true;
}

void PinholeRenderer::render(const SensorParams& p, const double R[9], const double t[3],
                             float* depth, uint8_t* mask) const {
  const int W = p.width, H = p.height;
  std::fill(depth, depth + size_t(W) * H, 0.0f);
  std::fill(mask, mask + size_t(W) * H, uint8_t(0));
  if (!mesh_.scene()) return;
  // Projected bounding box of the vertices (all in front of the camera).
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (size_t i = 0; i + 2 < v_.size(); i += 3) {
    double q[3];
    for (int r = 0; r < 3; ++r)
      q[r] = R[3 * r] * v_[i] + R[3 * r + 1] * v_[i + 1] + R[3 * r + 2] * v_[i + 2] + t[r];
    if (q[2] <= 1e-6) {  // behind the camera: trace everything
      u0 = v0 = 0;
      u1 = W;
      v1 = H;
      break;
    }
    const double u = p.fx * q[0] / q[2] + p.cx, v = p.fy * q[1] / q[2] + p.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u);
    v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const int xa = std::max(0, int(std::floor(u0)) - 1), xb = std::min(W - 1, int(std::ceil(u1)) + 1);
  const int ya = std::max(0, int(std::floor(v0)) - 1), yb = std::min(H - 1, int(std::ceil(v1)) + 1);
  // Object-frame origin -R^T t; direction R^T d with d_z = 1, so the hit's t is camera z.
  const float o[3] = {float(-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2])),
                      float(-(R[1] * t[0] + R[4] * t[1] + R[7] * t[2])),
                      float(-(R[2] * t[0] + R[5] * t[1] + R[8] * t[2]))};
  for (int y = ya; y <= yb; ++y)
    for (int x = xa; x <= xb; ++x) {
      const double d[3] = {(x + 0.5 - p.cx) / p.fx, (y + 0.5 - p.cy) / p.fy, 1.0};
      const float dir[3] = {float(R[0] * d[0] + R[3] * d[1] + R[6] * d[2]),
                            float(R[1] * d[0] + R[4] * d[1] + R[7] * d[2]),
                            float(R[2] * d[0] + R[5] * d[1] + R[8] * d[2])};
      float z;
      if (!mesh_.first_hit(o, dir, &z)) continue;
      depth[y * W + x] = z;
      mask[y * W + x] = 1;
    }
}

bool place_object(const SensorParams& p, const Mesh& m, const double R[9],
                  SplitMix* rng, Placement* out) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i + 2 < m.v.size(); i += 3)
    for (int r = 0; r < 3; ++r) {
      const double q = R[3 * r] * m.v[i] + R[3 * r + 1] * m.v[i + 1] + R[3 * r + 2] * m.v[i + 2];
      lo[r] = std::min(lo[r], q), hi[r] = std::max(hi[r], q);
    }
  const double w = hi[0] - lo[0], h = hi[1] - lo[1];
  const double fill = p.fill_lo + (p.fill_hi - p.fill_lo) * rng->uniform();
  const bool off = rng->uniform() < p.off_centre_fraction;
  const double ru = rng->uniform(), rv = rng->uniform();
  if (!(h > 0) || !(w > 0)) return false;
  // Distance of the object's centre (its AABB centre is the origin).
  double z = p.fy * h / (fill * p.height);
  // The near face projects larger than the centre: the extents must fit at
  // the nearest depth, inside the border on both sides.
  const double near = -lo[2];
  const double b = p.border_px;
  z = std::max(z, p.fx * w / (p.width - 2.0 * b - 2.0) + near);
  z = std::max(z, p.fy * h / (p.height - 2.0 * b - 2.0) + near);
  z = std::max(z, near + 0.2);  // the camera stays outside the object
  if (z > p.max_range_m) return false;
  const double dn = z - near;
  // Lateral offsets that keep the extents' projections at depth dn inside.
  const double x_lo = (b - p.cx) * dn / p.fx - lo[0], x_hi = (p.width - b - p.cx) * dn / p.fx - hi[0];
  const double y_lo = (b - p.cy) * dn / p.fy - lo[1], y_hi = (p.height - b - p.cy) * dn / p.fy - hi[1];
  double tx = 0.5 * (x_lo + x_hi), ty = 0.5 * (y_lo + y_hi);  // centred in the image
  if (off) {
    tx = x_lo + ru * (x_hi - x_lo);
    ty = y_lo + rv * (y_hi - y_lo);
  }
  out->t[0] = tx;
  out->t[1] = ty;
  out->t[2] = z;
  out->fill_target = fill;
  out->off_centre = off;
  return true;
}

void SensorBuffers::resize(const SensorParams& p) {
  const size_t n = size_t(p.width) * p.height;
  depth.resize(n);
  mask.resize(n);
  noisy_mask.resize(n);
  depth_mm.resize(n);
}

std::array<double, 9> crop_frame_rotation(const float ray_R[9], const std::array<double, 9>& R) {
  std::array<double, 9> Rc{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) Rc[3 * r + c] += double(ray_R[3 * k + r]) * R[3 * k + c];
  return Rc;
}

kernels::Camera sensor_camera(const SensorParams& p) {
  return kernels::Camera{float(p.fx), float(p.fy), float(p.cx), float(p.cy), 0};
}

bool sensor_view(const SensorParams& p, const PinholeRenderer& ren, const Mesh& mesh,
                 const double R[9], double scale, SplitMix* rng, uint64_t noise_seed,
                 SensorBuffers* buf, const kernels::AdapterParams& ap, float* crop,
                 uint8_t* crop_mask, kernels::AdapterInfo* info, SensorView* out, bool rectify) {
  out->reject = nullptr;
  // The mesh scaled by s at distance z looks like the mesh at z / s with its
  // depth times s: place and render in mesh units, then scale the depth.
  SensorParams q = p;
  q.max_range_m = p.max_range_m / scale;
  if (!place_object(q, mesh, R, rng, &out->placement)) {
    out->reject = "the object does not fit the sensor's range at the lowest fill";
    return false;
  }
  ren.render(p, R, out->placement.t, buf->depth.data(), buf->mask.data());
  if (scale != 1.0) {
    for (float& z : buf->depth) z = float(double(z) * scale);
    for (double& t : out->placement.t) t *= scale;
  }
  // The object must be seen whole: no mask pixel near the image border.
  int x0 = p.width, x1 = -1, y0 = p.height, y1 = -1;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      if (buf->mask[size_t(y) * p.width + x]) {
        x0 = std::min(x0, x), x1 = std::max(x1, x);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (x1 < 0 || x0 < p.border_px || y0 < p.border_px || x1 >= p.width - p.border_px ||
      y1 >= p.height - p.border_px) {
    out->reject = "no placement kept the object inside the image";
    return false;
  }
  apply_sensor_noise(p, buf->depth.data(), buf->mask.data(), noise_seed, buf->depth_mm.data(),
                     buf->noisy_mask.data());
  kernels::DepthImage img;
  img.width = p.width;
  img.height = p.height;
  img.depth_mm = buf->depth_mm.data();
  img.mask = buf->noisy_mask.data();
  if (kernels::adapt_view(img, sensor_camera(p), ap, crop, crop_mask, info) != Status::kOk) {
    out->reject = "the adapter rejected every placement";
    return false;
  }
  // The rectified crop replaces the adapter's (it needs only the adapter's
  // box and ray); the label's frame, ray_R, is the same.
  kernels::RectifyInfo ri;
  if (rectify && kernels::rectify_view(img, sensor_camera(p), ap, *info, crop, crop_mask, &ri) != Status::kOk) {
    out->reject = "the rectified crop failed";
    return false;
  }
  out->fill = double(y1 - y0 + 1) / p.height;
  return true;
}

}  // namespace hbeo::data
