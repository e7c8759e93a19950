// The object manifest read by `hbeo-data build` (format: docs/data.md).
// One object per tab-separated line: name class split family source mesh axis
// rotation size. '#' starts a comment line; the first non-comment line is the
// column header. Class names are checked against the known classes
// (resolve_classes); each object's metric size is reported and checked
// against its class's plausible range (size_report).
#pragma once
#include <array>
#include <string>
#include <vector>

#include "dataset.h"
#include "mesh.h"

namespace hbeo::data {

enum class SizeMode { kAuto, kFit, kGiven };

struct ManifestEntry {
  std::string file;  // the manifest's path (read_manifest), for messages
  int line = 0;
  std::string name, cls, family, source, mesh;
  Split split = Split::kTrain;
  std::array<double, 9> axis{};      // canonical = axis * p (signed permutation)
  bool has_rotation = false;
  std::array<double, 9> rotation{};  // applied first: p' = rotation * p
  SizeMode size_mode = SizeMode::kAuto;
  double size[3] = {0, 0, 0};        // metres, canonical x/y/z
  // size auto[:UNIT]: metres per mesh unit (auto: 1, auto:cm 0.01, ...) and
  // the unit as written ("m" for plain auto).
  double unit_m = 1.0;
  std::string unit = "m";
};

// "FILE:LINE" of an entry (just "line N" when it has no file).
std::string entry_where(const ManifestEntry& e);

// The classes hbeo-data knows without --classes (the default --classes,
// each with a procedural generator): car, airplane, sofa, chair, table, bed.
const std::vector<std::string>& standard_classes();

// Checks every entry's class against known: an exact match is kept; a match
// in another case ("Airplane") becomes the known spelling, with a note in
// *notes naming the row; anything else is an error naming the row
// (FILE:LINE), the class and the known classes. Families are then checked
// again for a split on both sides (the spelling may have hidden one).
bool resolve_classes(std::vector<ManifestEntry>* entries, const std::vector<std::string>& known,
                     std::vector<std::string>* notes, std::string* error);

// The plausible metric size (longest extent, metres) of a class, one table
// (docs/data.md): a size outside it is most often a mesh in other units.
struct ClassSize {
  const char* cls;
  double lo_m, hi_m;
};
const std::vector<ClassSize>& plausible_sizes();
const ClassSize* plausible_size(const std::string& cls);  // null: no range known

// The line that reports an entry's metric size, e.g.
//   "car-01 (car): longest extent 4.36 m (size auto: mesh units taken as metres)",
// and in *warning (cleared otherwise) a warning naming the row when the size
// is outside the class's plausible range.
std::string size_report(const ManifestEntry& e, double longest_m, std::string* warning);

// Errors name the file and line. Classes are not checked here (resolve_classes).
bool read_manifest(const std::string& path, std::vector<ManifestEntry>* out, std::string* error);
bool parse_manifest_line(const std::string& line, int line_no, ManifestEntry* e, std::string* error);
bool parse_axis_map(const std::string& s, std::array<double, 9>* M, std::string* error);

// Loads the entry's mesh and brings it to the canonical axes and metric size
// (rotation, axis map, catalog fit); not yet normalised. metric_size gets the
// object's extents in metres. source "pkg:NAME" resolves under cache/NAME,
// "dir:PATH" is a folder (relative paths from base_dir, the manifest's folder).
// mesh "A.sh3f!B.obj" reads B out of the zip A; "F#NODE" (also
// "A.sh3f!B.obj#NODE") only the node NODE of F's scene, with its children, in
// its world transform (mesh.h load_mesh_file). An ".acc" with a TORCS car
// XML beside it gets its wheels (torcs.h) unless torcs_wheels is false or a
// node is selected.
bool load_entry_mesh(const ManifestEntry& e, const std::string& cache, const std::string& base_dir,
                     Mesh* out, float metric_size[3], std::string* error, bool torcs_wheels = true);

}  // namespace hbeo::data
