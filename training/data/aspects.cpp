#include "aspects.h"

#include <algorithm>
#include <cstdio>
#include <map>

namespace hbeo::data {

bool proportions_of(const double e[3], Proportions* p) {
  if (!(e[0] > 0)) return false;
  p->height = e[1] / e[0];
  p->width = e[2] / e[0];
  return true;
}

void quantiles5(std::vector<double> v, double q[5]) {
  for (int i = 0; i < 5; ++i) q[i] = 0;
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  const double at[5] = {0.0, 0.1, 0.5, 0.9, 1.0};
  for (int i = 0; i < 5; ++i) {
    // Nearest rank: the smallest value with at least a fraction at[i] at or below it.
    size_t k = size_t(at[i] * double(v.size()) + 0.999999);
    k = k == 0 ? 0 : k - 1;
    q[i] = v[std::min(k, v.size() - 1)];
  }
}

namespace {

AspectRow make_row(const std::string& cls, const std::string& kind, const std::vector<Proportions>& ps) {
  AspectRow r;
  r.cls = cls;
  r.kind = kind;
  r.count = ps.size();
  std::vector<double> h, w;
  for (const auto& p : ps) {
    h.push_back(p.height);
    w.push_back(p.width);
  }
  quantiles5(h, r.height_q);
  quantiles5(w, r.width_q);
  return r;
}

}  // namespace

bool aspect_rows(const std::vector<ManifestEntry>& entries, const AspectOptions& o, std::vector<AspectRow>* rows,
                 std::string* error) {
  std::vector<std::string> classes = o.classes;
  if (classes.empty())
    for (const auto& c : standard_classes())
      if (has_generator(c)) classes.push_back(c);
  for (const auto& cls : classes) {
    std::vector<Proportions> train, held;
    for (const auto& e : entries) {
      if (e.cls != cls) continue;
      Mesh m;
      float metric[3];
      if (!load_entry_mesh(e, o.cache, o.base_dir, &m, metric, error)) return false;
      const double ext[3] = {metric[0], metric[1], metric[2]};
      Proportions p;
      if (!proportions_of(ext, &p)) {
        *error = entry_where(e) + ": " + e.name + " has no extent along X";
        return false;
      }
      (e.split == Split::kTrain ? train : held).push_back(p);
    }
    rows->push_back(make_row(cls, "real train", train));
    rows->push_back(make_row(cls, "real val+test", held));
    if (!has_generator(cls)) continue;
    for (int version : o.generator_versions) {
      std::vector<Proportions> ps;
      for (int i = 0; i < o.procedural; ++i) {
        SplitMix g{o.seed * 0x9E3779B97F4A7C15ull + uint64_t(i) * 0xC2B2AE3D27D4EB4Full + 1};
        Mesh m;
        ProceduralOptions po;
        po.version = version;
        po.table_long_z = o.table_long_z;
        if (!generate_shape(cls, &g, &m, error, po)) return false;
        Aabb b;
        if (!mesh_bounds(m, &b, error)) return false;
        const double ext[3] = {b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]};
        Proportions p;
        if (!proportions_of(ext, &p)) {
          *error = "aspects: a procedural " + cls + " has no extent along X";
          return false;
        }
        ps.push_back(p);
      }
      rows->push_back(make_row(cls, "procedural v" + std::to_string(version), ps));
    }
  }
  return true;
}

std::string format_aspect_rows(const std::vector<AspectRow>& rows) {
  std::string s;
  char line[256];
  std::snprintf(line, sizeof line, "%-9s %-14s %5s  %-30s  %-30s\n", "class", "kind", "n",
                "height y/x: p10 p50 p90 (min..max)", "width z/x: p10 p50 p90 (min..max)");
  s += line;
  for (const auto& r : rows) {
    if (r.count == 0) {
      std::snprintf(line, sizeof line, "%-9s %-14s %5zu\n", r.cls.c_str(), r.kind.c_str(), r.count);
    } else {
      std::snprintf(line, sizeof line,
                    "%-9s %-14s %5zu  %4.2f %4.2f %4.2f (%4.2f..%4.2f)    %4.2f %4.2f %4.2f (%4.2f..%4.2f)\n",
                    r.cls.c_str(), r.kind.c_str(), r.count, r.height_q[1], r.height_q[2], r.height_q[3],
                    r.height_q[0], r.height_q[4], r.width_q[1], r.width_q[2], r.width_q[3], r.width_q[0],
                    r.width_q[4]);
    }
    s += line;
  }
  return s;
}

}  // namespace hbeo::data
