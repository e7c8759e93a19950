// A closed box as OBJ text (1-based indices), sx x sy x sz mesh units,
// centred on the origin: the tiny mesh the pipeline tests load.
#pragma once
#include <string>

#include "procedural.h"

namespace hbeo::data::testing {

inline std::string box_obj(double sx, double sy, double sz) {
  Mesh m;
  add_box(&m, 0, 0, 0, sx / 2, sy / 2, sz / 2);
  std::string s = "# box\n";
  for (size_t i = 0; i < m.num_vertices(); ++i)
    s += "v " + std::to_string(m.v[3 * i]) + " " + std::to_string(m.v[3 * i + 1]) + " " +
         std::to_string(m.v[3 * i + 2]) + "\n";
  for (size_t t = 0; t < m.num_triangles(); ++t)
    s += "f " + std::to_string(m.f[3 * t] + 1) + " " + std::to_string(m.f[3 * t + 1] + 1) + " " +
         std::to_string(m.f[3 * t + 2] + 1) + "\n";
  return s;
}

}  // namespace hbeo::data::testing
