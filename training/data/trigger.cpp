#include "trigger.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "procedural.h"
#include "xml_attr.h"

namespace hbeo::data {
namespace {

// The tag that starts at the first "<name" at or after `from` (up to its
// '>'), or "" when there is none.
std::string tag_at(const std::string& xml, const std::string& name, size_t from, size_t* at) {
  size_t p = from;
  for (;;) {
    p = xml.find("<" + name, p);
    if (p == std::string::npos) return {};
    const char c = p + 1 + name.size() < xml.size() ? xml[p + 1 + name.size()] : '\0';
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '>' || c == '/') break;
    p += 1 + name.size();
  }
  const size_t e = xml.find('>', p);
  if (e == std::string::npos) return {};
  if (at) *at = p;
  return xml.substr(p, e - p);
}

// n numbers separated by commas and/or spaces, all finite.
bool numbers(const std::string& s, int n, double* out) {
  const char* p = s.c_str();
  for (int i = 0; i < n; ++i) {
    while (*p == ' ' || *p == ',' || *p == '\t') ++p;
    char* end = nullptr;
    out[i] = std::strtod(p, &end);
    if (end == p || !std::isfinite(out[i])) return false;
    p = end;
  }
  while (*p == ' ' || *p == '\t') ++p;
  return *p == '\0';
}

bool number_attr(const std::string& tag, const std::string& tag_name, const std::string& key, int n,
                 double* out, std::string* error) {
  std::string v;
  if (!xml_attr(tag, key, &v)) {
    *error = "<" + tag_name + "> has no " + key + "=\"...\"";
    return false;
  }
  if (!numbers(v, n, out)) {
    *error = "<" + tag_name + "> " + key + "=\"" + v + "\" is not " + std::to_string(n) + " number(s)";
    return false;
  }
  return true;
}

}  // namespace

bool parse_trigger_vehicle(const std::string& xml, TriggerVehicle* out, std::string* error) {
  TriggerVehicle v;
  size_t at = 0;
  const std::string gen = tag_at(xml, "genparams", 0, &at);
  if (gen.empty()) {
    *error = "no <genparams> tag";
    return false;
  }
  if (!xml_attr(gen, "wheelmodel", &v.wheel_model) || v.wheel_model.empty()) {
    *error = "<genparams> has no wheelmodel=\"...\"";
    return false;
  }
  size_t part_at = 0;
  const std::string part = tag_at(xml, "part", 0, &part_at);
  if (part.empty()) {
    *error = "no <part> tag";
    return false;
  }
  if (!xml_attr(part, "model", &v.model) || v.model.empty()) {
    *error = "<part> has no model=\"...\"";
    return false;
  }
  if (!number_attr(part, "part", "pos", 3, v.part_pos, error) ||
      !number_attr(part, "part", "scale", 1, &v.scale, error))
    return false;
  std::string ori;
  if (xml_attr(part, "orientation", &ori)) {
    double q[4];
    if (!numbers(ori, 4, q) || q[0] != 1 || q[1] != 0 || q[2] != 0 || q[3] != 0) {
      *error = "<part> orientation=\"" + ori + "\" is not the identity (1, 0, 0, 0)";
      return false;
    }
  }
  const size_t part_end = xml.find("</part>", part_at);
  for (size_t p = part_at;;) {
    size_t w_at = 0;
    const std::string w = tag_at(xml, "wheel", p, &w_at);
    if (w.empty() || (part_end != std::string::npos && w_at > part_end)) break;
    TriggerWheel tw;
    if (!number_attr(w, "wheel", "pos", 3, tw.pos, error) ||
        !number_attr(w, "wheel", "radius", 1, &tw.radius, error))
      return false;
    if (!(tw.radius > 0)) {
      *error = "<wheel> radius must be positive";
      return false;
    }
    v.wheels.push_back(tw);
    p = w_at + 1;
  }
  if (v.wheels.empty()) {
    *error = "<part> has no <wheel>";
    return false;
  }
  if (!(v.scale > 0)) {
    *error = "<part> scale must be positive";
    return false;
  }
  *out = v;
  return true;
}

bool load_trigger_vehicle(const std::string& zip_path, const std::string& inner, Mesh* out,
                          std::string* error) {
  const std::string where = zip_path + "!" + inner + ": ";
  std::vector<char> buf;
  if (!read_zip_entry(zip_path, inner, &buf, error)) return false;
  TriggerVehicle v;
  std::string err;
  if (!parse_trigger_vehicle(std::string(buf.begin(), buf.end()), &v, &err)) {
    *error = where + err;
    return false;
  }
  const size_t sl = inner.find_last_of('/');
  const std::string dir = sl == std::string::npos ? std::string() : inner.substr(0, sl + 1);
  Mesh body, wheel;
  if (!load_mesh_zip(zip_path, dir + v.model, &body, error) ||
      !load_mesh_zip(zip_path, dir + v.wheel_model, &wheel, error))
    return false;
  Aabb wb;
  if (!mesh_bounds(wheel, &wb, error)) return false;
  // The wheel mesh's own units do not follow wheelscale (cordo: a 29.8-unit
  // radius, wheelscale 0.033, radius="0.3"), so only its proportions are
  // used: width / diameter of the mesh, times the XML's diameter.
  const double e[3] = {wb.hi[0] - wb.lo[0], wb.hi[1] - wb.lo[1], wb.hi[2] - wb.lo[2]};
  const double aspect = std::min({e[0], e[1], e[2]}) / std::max({e[0], e[1], e[2]});
  if (!(aspect > 0)) {
    *error = where + "the wheel mesh " + v.wheel_model + " is flat";
    return false;
  }
  for (size_t i = 0; i < body.v.size(); ++i) body.v[i] = float(body.v[i] * v.scale + v.part_pos[i % 3]);
  for (const TriggerWheel& w : v.wheels) {
    const double c[3] = {v.part_pos[0] + w.pos[0], v.part_pos[1] + w.pos[1], v.part_pos[2] + w.pos[2]};
    add_cylinder(&body, 0, c, w.radius, w.radius * aspect, 24);
  }
  *out = std::move(body);
  return true;
}

}  // namespace hbeo::data
