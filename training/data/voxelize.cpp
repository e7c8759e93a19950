#include "voxelize.h"

#include <algorithm>
#include <cmath>

namespace hbeo::data {
namespace {

struct V3 {
  double x, y, z;
};
V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Separating axis test, triangle (v0,v1,v2) relative to the box centre against
// a box of half-size h (Akenine-Moeller 2001): 9 edge axes, 3 box faces, the
// triangle plane. Closed test: touching counts as overlap.
bool tri_box(V3 v0, V3 v1, V3 v2, double h) {
  const V3 e[3] = {sub(v1, v0), sub(v2, v1), sub(v0, v2)};
  const V3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const V3& ei : e)
    for (const V3& a : axes) {
      const V3 ax = cross(a, ei);
      const double p0 = dot(ax, v0), p1 = dot(ax, v1), p2 = dot(ax, v2);
      const double r = h * (std::fabs(ax.x) + std::fabs(ax.y) + std::fabs(ax.z));
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  if (std::min({v0.x, v1.x, v2.x}) > h || std::max({v0.x, v1.x, v2.x}) < -h) return false;
  if (std::min({v0.y, v1.y, v2.y}) > h || std::max({v0.y, v1.y, v2.y}) < -h) return false;
  if (std::min({v0.z, v1.z, v2.z}) > h || std::max({v0.z, v1.z, v2.z}) < -h) return false;
  const V3 n = cross(e[0], e[1]);
  const double d = dot(n, v0);
  const double r = h * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z));
  return std::fabs(d) <= r;
}

}  // namespace

bool voxelize_solid(const Mesh& m, int g, std::vector<uint8_t>* occ, VoxelStats* stats,
                    std::string* error) {
  if (g < 2 || g > 256) {
    *error = "grid size " + std::to_string(g) + " outside 2..256";
    return false;
  }
  if (m.f.empty()) {
    *error = "empty mesh (no triangles)";
    return false;
  }
  const size_t nv = m.num_vertices();
  const double vs = 1.0 / g, h = 0.5 * vs;
  std::vector<uint8_t> surf(size_t(g) * g * g, 0);
  for (size_t t = 0; t + 2 < m.f.size(); t += 3) {
    V3 p[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = m.f[t + k];
      if (size_t(i) >= nv) {
        *error = "triangle index out of range";
        return false;
      }
      p[k] = {m.v[3 * size_t(i)], m.v[3 * size_t(i) + 1], m.v[3 * size_t(i) + 2]};
      if (!std::isfinite(p[k].x) || !std::isfinite(p[k].y) || !std::isfinite(p[k].z)) {
        *error = "non-finite vertex coordinate";
        return false;
      }
    }
    int lo[3], hi[3];
    const double* c[3] = {&p[0].x, &p[1].x, &p[2].x};
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double mn = std::min({c[0][a], c[1][a], c[2][a]});
      const double mx = std::max({c[0][a], c[1][a], c[2][a]});
      lo[a] = std::max(0, int(std::floor((mn + 0.5) * g)) - 1);
      hi[a] = std::min(g - 1, int(std::floor((mx + 0.5) * g)) + 1);
      if (lo[a] > hi[a]) outside = true;
    }
    if (outside) continue;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          uint8_t& s = surf[(size_t(z) * g + y) * g + x];
          if (s) continue;
          const V3 ctr{(x + 0.5) * vs - 0.5, (y + 0.5) * vs - 0.5, (z + 0.5) * vs - 0.5};
          if (tri_box(sub(p[0], ctr), sub(p[1], ctr), sub(p[2], ctr), h)) s = 1;
        }
  }
  // Flood fill the outside over a grid padded by one voxel, so the outside is
  // connected even where the surface touches the cube's faces.
  const int G = g + 2;
  std::vector<uint8_t> outside(size_t(G) * G * G, 0);
  auto at = [&](int x, int y, int z) { return (size_t(z) * G + y) * G + x; };
  auto is_surf = [&](int x, int y, int z) {
    if (x < 1 || y < 1 || z < 1 || x > g || y > g || z > g) return false;
    return surf[(size_t(z - 1) * g + (y - 1)) * g + (x - 1)] != 0;
  };
  std::vector<int> stack;
  stack.push_back(0);
  outside[0] = 1;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const int x = i % G, y = (i / G) % G, z = i / (G * G);
    const int nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z}, {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
    for (const auto& q : nb) {
      if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= G || q[1] >= G || q[2] >= G) continue;
      const size_t j = at(q[0], q[1], q[2]);
      if (outside[j] || is_surf(q[0], q[1], q[2])) continue;
      outside[j] = 1;
      stack.push_back(int(j));
    }
  }
  occ->assign(size_t(g) * g * g, 0);
  VoxelStats st;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const size_t i = (size_t(z) * g + y) * g + x;
        if (surf[i]) {
          (*occ)[i] = 1;
          ++st.surface;
        } else if (!outside[at(x + 1, y + 1, z + 1)]) {
          (*occ)[i] = 1;
          ++st.inside;
        }
      }
  if (stats) *stats = st;
  if (st.surface == 0) {
    *error = "mesh does not touch the voxel grid";
    return false;
  }
  return true;
}

std::vector<uint8_t> pack_voxels(const std::vector<uint8_t>& occ) {
  std::vector<uint8_t> out((occ.size() + 7) / 8, 0);
  for (size_t i = 0; i < occ.size(); ++i)
    if (occ[i]) out[i >> 3] |= uint8_t(1u << (i & 7));
  return out;
}

}  // namespace hbeo::data
