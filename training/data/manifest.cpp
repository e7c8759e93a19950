#include "manifest.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

#include "torcs.h"
#include "trigger.h"

namespace hbeo::data {
namespace {

std::vector<std::string> split_on(const std::string& s, char c) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == c) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(ch);
    }
  }
  out.push_back(cur);
  return out;
}

bool parse_numbers(const std::string& s, size_t n, double* out) {
  std::string t = s;
  for (char& c : t)
    if (c == ',') c = ' ';
  std::istringstream in(t);
  for (size_t i = 0; i < n; ++i)
    if (!(in >> out[i]) || !std::isfinite(out[i])) return false;
  std::string rest;
  return !(in >> rest);
}

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// The mesh units `size auto:UNIT` names, in metres.
struct Unit {
  const char* name;
  double metres;
};
const Unit kUnits[] = {{"m", 1.0},     {"dm", 0.1},      {"cm", 0.01},     {"mm", 0.001},
                       {"km", 1000.0}, {"in", 0.0254},   {"ft", 0.3048},   {"yd", 0.9144}};

std::string unit_list() {
  std::string s;
  for (const Unit& u : kUnits) s += std::string(s.empty() ? "" : ", ") + u.name;
  return s;
}

bool parse_unit(const std::string& s, double* metres) {
  for (const Unit& u : kUnits)
    if (s == u.name) {
      *metres = u.metres;
      return true;
    }
  double f;
  if (!parse_numbers(s, 1, &f) || !(f > 0)) return false;
  *metres = f;
  return true;
}

std::string lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return s;
}

// A family on both sides of a split would leak a design into evaluation.
bool check_family_splits(const std::vector<ManifestEntry>& es, std::string* error) {
  for (size_t i = 0; i < es.size(); ++i)
    for (size_t j = i + 1; j < es.size(); ++j) {
      const auto& a = es[i];
      const auto& b = es[j];
      if (a.family == b.family && a.cls == b.cls && a.split != b.split) {
        *error = a.file + ": family '" + a.family + "' is in two splits (lines " + std::to_string(a.line) +
                 ", " + std::to_string(b.line) + ")";
        return false;
      }
    }
  return true;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

std::string metres(double v) {
  char b[32];
  std::snprintf(b, sizeof b, v < 10 ? "%.2f" : "%.1f", v);
  return b;
}

}  // namespace

bool parse_axis_map(const std::string& s, std::array<double, 9>* M, std::string* error) {
  const auto parts = split_on(s, ',');
  if (parts.size() != 3) {
    *error = "axis map '" + s + "' must have three entries like '-x,y,-z'";
    return false;
  }
  M->fill(0);
  bool used[3] = {false, false, false};
  for (int r = 0; r < 3; ++r) {
    std::string p = parts[r];
    double sign = 1;
    if (!p.empty() && (p[0] == '-' || p[0] == '+')) {
      sign = p[0] == '-' ? -1 : 1;
      p = p.substr(1);
    }
    if (p.size() != 1 || p[0] < 'x' || p[0] > 'z' || used[p[0] - 'x']) {
      *error = "axis map '" + s + "' is not a signed permutation of x,y,z";
      return false;
    }
    used[p[0] - 'x'] = true;
    (*M)[3 * r + (p[0] - 'x')] = sign;
  }
  // A mirror would flip the object's handedness (front/left swap).
  const auto& m = *M;
  const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                     m[2] * (m[3] * m[7] - m[4] * m[6]);
  if (det < 0) {
    *error = "axis map '" + s + "' is a reflection (determinant -1)";
    return false;
  }
  return true;
}

bool parse_manifest_line(const std::string& raw, int line_no, ManifestEntry* e, std::string* error) {
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto c = split_on(line, '\t');
  const std::string where = "line " + std::to_string(line_no) + ": ";
  if (c.size() != 9) {
    *error = where + "expected 9 tab-separated columns, got " + std::to_string(c.size());
    return false;
  }
  for (size_t i = 0; i < c.size(); ++i)
    if (c[i].empty()) {
      *error = where + "column " + std::to_string(i + 1) + " is empty (use '-' for none)";
      return false;
    }
  ManifestEntry m;
  m.line = line_no;
  m.name = c[0];
  m.cls = c[1];
  m.family = c[3];
  m.source = c[4];
  m.mesh = c[5];
  if (m.name.size() > 63) {
    *error = where + "name longer than 63 bytes";
    return false;
  }
  if (m.cls.size() > 31) {
    *error = where + "class name longer than 31 bytes";
    return false;
  }
  if (!parse_split(c[2], &m.split)) {
    *error = where + "split '" + c[2] + "' is not train, val or test";
    return false;
  }
  std::string mesh_path, node;
  if (split_node_selector(m.mesh, &mesh_path, &node) && (mesh_path.empty() || node.empty())) {
    *error = where + "mesh '" + m.mesh + "': a node selector is FILE#NODE, with a file before the '#' and a "
             "node name after it";
    return false;
  }
  if (m.source.rfind("pkg:", 0) != 0 && m.source.rfind("dir:", 0) != 0) {
    *error = where + "source '" + m.source + "' must start with pkg: or dir:";
    return false;
  }
  std::string err;
  if (!parse_axis_map(c[6], &m.axis, &err)) {
    *error = where + err;
    return false;
  }
  if (c[7] != "-") {
    if (!parse_numbers(c[7], 9, m.rotation.data())) {
      *error = where + "rotation must be '-' or 9 numbers (row-major)";
      return false;
    }
    m.has_rotation = true;
  }
  if (c[8] == "auto" || c[8].rfind("auto:", 0) == 0) {
    m.size_mode = SizeMode::kAuto;
    if (c[8] != "auto" && !parse_unit(c[8].substr(5), &m.unit_m)) {
      *error = where + "size '" + c[8] + "': the unit after auto: must be one of " + unit_list() +
               " or a positive number of metres per mesh unit";
      return false;
    }
    if (c[8] != "auto") m.unit = c[8].substr(5);
  } else {
    std::string s = c[8];
    m.size_mode = SizeMode::kGiven;
    if (s.rfind("fit:", 0) == 0) {
      m.size_mode = SizeMode::kFit;
      s = s.substr(4);
    }
    if (!parse_numbers(s, 3, m.size) || !(m.size[0] > 0 && m.size[1] > 0 && m.size[2] > 0)) {
      *error = where + "size must be 'auto', 'auto:UNIT' (" + unit_list() +
               "), 'x,y,z' or 'fit:x,y,z' (positive metres)";
      return false;
    }
  }
  *e = std::move(m);
  return true;
}

bool read_manifest(const std::string& path, std::vector<ManifestEntry>* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open manifest";
    return false;
  }
  std::string line;
  int no = 0;
  bool header = false;
  out->clear();
  while (std::getline(in, line)) {
    ++no;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    if (!header) {  // the column header line
      if (line.rfind("name\tclass", 0) != 0) {
        *error = path + ": line " + std::to_string(no) + ": expected the header 'name<TAB>class<TAB>...'";
        return false;
      }
      header = true;
      continue;
    }
    ManifestEntry e;
    std::string err;
    if (!parse_manifest_line(line, no, &e, &err)) {
      *error = path + ": " + err;
      return false;
    }
    for (const auto& o : *out)
      if (o.name == e.name) {
        *error = path + ": line " + std::to_string(no) + ": duplicate name '" + e.name + "'";
        return false;
      }
    e.file = path;
    out->push_back(std::move(e));
  }
  if (!header) {
    *error = path + ": no header line";
    return false;
  }
  return check_family_splits(*out, error);
}

std::string entry_where(const ManifestEntry& e) {
  return e.file.empty() ? "line " + std::to_string(e.line) : e.file + ":" + std::to_string(e.line);
}

const std::vector<std::string>& standard_classes() {
  static const std::vector<std::string> k = {"car", "airplane", "sofa", "chair", "table", "bed"};
  return k;
}

bool resolve_classes(std::vector<ManifestEntry>* entries, const std::vector<std::string>& known,
                     std::vector<std::string>* notes, std::string* error) {
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  for (auto& e : *entries) {
    if (std::find(known.begin(), known.end(), e.cls) != known.end()) continue;
    std::vector<std::string> near;
    for (const auto& k : known)
      if (lower(k) == lower(e.cls) && std::find(near.begin(), near.end(), k) == near.end()) near.push_back(k);
    if (near.size() == 1) {
      notes->push_back(entry_where(e) + ": class '" + e.cls + "' read as '" + near[0] +
                       "' (class names match without regard to case)");
      e.cls = near[0];
      continue;
    }
    *error = entry_where(e) + ": unknown class '" + e.cls + "' (" + e.name + "); known classes: " + list +
             (near.size() > 1 ? " (it matches several of them in another case)" : "") +
             ". A class of your own must be named in --classes";
    return false;
  }
  return check_family_splits(*entries, error);
}

const std::vector<ClassSize>& plausible_sizes() {
  // Longest extent in metres. Generous on purpose: the warning is for meshes
  // off by a unit (x100, x1000, x0.0254), not for unusual designs.
  static const std::vector<ClassSize> k = {{"car", 2.0, 7.0},   {"airplane", 4.0, 85.0},
                                           {"sofa", 1.0, 4.0},  {"chair", 0.3, 1.5},
                                           {"table", 0.3, 4.0}, {"bed", 0.7, 3.5}};
  return k;
}

const ClassSize* plausible_size(const std::string& cls) {
  for (const auto& c : plausible_sizes())
    if (cls == c.cls) return &c;
  return nullptr;
}

std::string size_report(const ManifestEntry& e, double longest_m, std::string* warning) {
  std::string how;
  if (e.size_mode == SizeMode::kAuto)
    how = e.unit == "m" && e.unit_m == 1.0 ? "size auto: mesh units taken as metres"
                                           : "size auto:" + e.unit + ", " + number(e.unit_m) + " m per mesh unit";
  else
    how = "size from the manifest's size column";
  const std::string line = e.name + " (" + e.cls + "): longest extent " + metres(longest_m) + " m (" + how + ")";
  warning->clear();
  const ClassSize* p = plausible_size(e.cls);
  if (p && !(longest_m >= p->lo_m && longest_m <= p->hi_m)) {
    *warning = entry_where(e) + ": " + e.name + " (" + e.cls + "): longest extent " + metres(longest_m) +
               " m is outside the plausible " + number(p->lo_m) + "-" + number(p->hi_m) + " m of a " + e.cls;
    if (e.size_mode == SizeMode::kAuto)
      *warning += e.unit == "m" && e.unit_m == 1.0
                      ? "; size auto takes mesh units as metres: if the mesh is in other units, name them "
                        "(e.g. auto:cm, auto:mm, auto:in; docs/data.md)"
                      : "; check the unit in the size column (" + e.unit + ")";
    else
      *warning += "; check the size column";
  }
  return line;
}

bool load_entry_mesh(const ManifestEntry& e, const std::string& cache, const std::string& base_dir,
                     Mesh* out, float metric_size[3], std::string* error, bool torcs_wheels) {
  std::string root;
  if (e.source.rfind("pkg:", 0) == 0) {
    if (cache.empty()) {
      *error = e.name + ": needs the package cache (--cache)";
      return false;
    }
    root = cache + "/" + e.source.substr(4);
    if (!file_exists(root)) {
      *error = e.name + ": package folder " + root + " missing (run 'hbeo-data fetch --cache " + cache + "')";
      return false;
    }
  } else {
    root = e.source.substr(4);
    if (root.empty() || root[0] != '/') root = base_dir + "/" + root;
  }
  Mesh m;
  std::string err;
  // "FILE#NODE": one node of the file's scene, with its children (mesh.h).
  std::string mesh, node;
  split_node_selector(e.mesh, &mesh, &node);
  const size_t bang = mesh.find('!');
  if (bang != std::string::npos) {
    const std::string zip = root + "/" + mesh.substr(0, bang);
    if (!file_exists(zip)) {
      *error = e.name + ": archive " + zip + " not found";
      return false;
    }
    const std::string inner = mesh.substr(bang + 1);
    // A Trigger Rally vehicle: body and wheels from its XML (trigger.h).
    const bool vehicle = inner.size() > 8 && inner.compare(inner.size() - 8, 8, ".vehicle") == 0;
    if (vehicle && !node.empty()) {
      *error = e.name + ": a .vehicle is built from its XML; it has no node to select with '#'";
      return false;
    }
    if (!(vehicle ? load_trigger_vehicle(zip, inner, &m, &err) : load_mesh_zip(zip, inner, &m, &err, node))) {
      *error = e.name + ": " + err;
      return false;
    }
  } else {
    const std::string p = root + "/" + mesh;
    if (!file_exists(p)) {
      *error = e.name + ": mesh file " + p + " not found";
      return false;
    }
    if (!load_mesh_file(p, &m, &err, node)) {
      *error = e.name + ": " + err;
      return false;
    }
    // A TORCS car (an .acc with its XML beside it): the body comes without
    // wheels; put them back where the XML says (torcs.h). Not for one node of
    // the file: the XML places the wheels against the whole car.
    if (torcs_wheels && node.empty() && p.size() > 4 && p.compare(p.size() - 4, 4, ".acc") == 0) {
      std::vector<TorcsWheel> wheels;
      if (load_torcs_wheels(p, &wheels, &err)) {
        add_torcs_wheels(&m, wheels);
      } else if (!err.empty()) {
        *error = e.name + ": " + err;
        return false;
      }
    }
  }
  if (e.has_rotation) apply_linear(&m, e.rotation);
  apply_linear(&m, e.axis);
  Aabb b;
  if (!mesh_bounds(m, &b, &err)) {
    *error = e.name + ": " + err;
    return false;
  }
  if (e.size_mode == SizeMode::kFit) {
    if (!fit_extents(&m, e.size, &err)) {
      *error = e.name + ": " + err;
      return false;
    }
  }
  for (int k = 0; k < 3; ++k)
    metric_size[k] = e.size_mode == SizeMode::kAuto ? float((b.hi[k] - b.lo[k]) * e.unit_m) : float(e.size[k]);
  *out = std::move(m);
  return true;
}

}  // namespace hbeo::data
