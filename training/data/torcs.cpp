#include "torcs.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "procedural.h"
#include "xml_attr.h"

namespace hbeo::data {
namespace {

// The body of <section name="NAME"> ... </section> (sections of a car's XML
// do not nest where these are read). Empty if absent.
std::string section(const std::string& xml, const std::string& name) {
  const std::string open = "<section name=\"" + name + "\"";
  const size_t a = xml.find(open);
  if (a == std::string::npos) return {};
  const size_t b = xml.find("</section>", a);
  return b == std::string::npos ? std::string() : xml.substr(a, b - a);
}

double unit_scale(const std::string& u) {  // to metres; 0 = unknown unit
  if (u == "m") return 1.0;
  if (u == "cm") return 0.01;
  if (u == "mm") return 0.001;
  if (u == "in") return 0.0254;
  if (u == "ft") return 0.3048;
  return 0.0;
}

// <attnum name="NAME" ... val="V"/> in `sec`, in metres (default_unit when
// the tag has no unit; "" = dimensionless).
bool attnum(const std::string& sec, const std::string& sec_name, const std::string& name,
            const std::string& default_unit, double* out, std::string* error) {
  const std::string key = "name=\"" + name + "\"";
  size_t p = 0;
  for (;;) {
    p = sec.find("<attnum", p);
    if (p == std::string::npos) break;
    const size_t e = sec.find('>', p);
    if (e == std::string::npos) break;
    const std::string tag = sec.substr(p, e - p);
    p = e;
    if (tag.find(key) == std::string::npos) continue;
    std::string val, unit;
    if (!xml_attr(tag, "val", &val)) break;
    char* end = nullptr;
    const double v = std::strtod(val.c_str(), &end);
    if (end == val.c_str() || !std::isfinite(v)) {
      *error = "section '" + sec_name + "': '" + name + "' has no number (val=\"" + val + "\")";
      return false;
    }
    if (!xml_attr(tag, "unit", &unit)) unit = default_unit;
    if (unit.empty()) {
      *out = v;
      return true;
    }
    const double s = unit_scale(unit);
    if (s == 0.0) {
      *error = "section '" + sec_name + "': '" + name + "' has an unknown unit '" + unit + "'";
      return false;
    }
    *out = v * s;
    return true;
  }
  *error = "section '" + sec_name + "': no attribute '" + name + "'";
  return false;
}

}  // namespace

bool parse_torcs_wheels(const std::string& xml, std::vector<TorcsWheel>* out, std::string* error) {
  out->clear();
  for (const char* axle : {"Front", "Rear"}) {
    const std::string axle_name = std::string(axle) + " Axle";
    const std::string a = section(xml, axle_name);
    if (a.empty()) {
      *error = "no section '" + axle_name + "'";
      return false;
    }
    double xpos;
    if (!attnum(a, axle_name, "xpos", "m", &xpos, error)) return false;
    for (const char* side : {"Right", "Left"}) {
      const std::string wn = std::string(axle) + " " + side + " Wheel";
      const std::string w = section(xml, wn);
      if (w.empty()) {
        *error = "no section '" + wn + "'";
        return false;
      }
      double ypos, rim, width, ratio, ride;
      if (!attnum(w, wn, "ypos", "m", &ypos, error) || !attnum(w, wn, "rim diameter", "in", &rim, error) ||
          !attnum(w, wn, "tire width", "mm", &width, error) ||
          !attnum(w, wn, "tire height-width ratio", "", &ratio, error) ||
          !attnum(w, wn, "ride height", "mm", &ride, error))
        return false;
      if (!(rim > 0) || !(width > 0) || !(ratio > 0) || !(ride >= 0)) {
        *error = "section '" + wn + "': non-positive wheel size";
        return false;
      }
      TorcsWheel t;
      t.radius = rim / 2 + width * ratio;
      t.half_width = width / 2;
      t.x = xpos;
      t.y = t.radius - ride;
      // ypos is the lateral offset (right wheels negative); the mesh's width
      // axis is Z. The two sides of every car in the manifest mirror each
      // other (|ypos| equal to 4 cm), so the side's sign convention does not
      // change the shape.
      t.z = ypos;
      out->push_back(t);
    }
  }
  return true;
}

bool load_torcs_wheels(const std::string& acc_path, std::vector<TorcsWheel>* out, std::string* error) {
  error->clear();
  const size_t slash = acc_path.find_last_of('/');
  const size_t dot = acc_path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return false;
  const std::string xml_path = acc_path.substr(0, dot) + ".xml";
  std::ifstream in(xml_path, std::ios::binary);
  if (!in) return false;
  std::stringstream ss;
  ss << in.rdbuf();
  if (!parse_torcs_wheels(ss.str(), out, error)) {
    *error = xml_path + ": " + *error;
    return false;
  }
  return true;
}

void add_torcs_wheels(Mesh* m, const std::vector<TorcsWheel>& wheels) {
  for (const TorcsWheel& w : wheels) {
    const double c[3] = {w.x, w.y, w.z};
    add_cylinder(m, 2, c, w.radius, w.half_width, 24);
  }
}

}  // namespace hbeo::data
