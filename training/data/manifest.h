// The object manifest read by `hbeo-data build` (format: docs/data.md).
// One object per tab-separated line: name class split family source mesh axis
// rotation size. '#' starts a comment line; the first non-comment line is the
// column header.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "dataset.h"
#include "mesh.h"

namespace hbeo::data {

enum class SizeMode { kAuto, kFit, kGiven };

struct ManifestEntry {
  int line = 0;
  std::string name, cls, family, source, mesh;
  Split split = Split::kTrain;
  std::array<double, 9> axis{};      // canonical = axis * p (signed permutation)
  bool has_rotation = false;
  std::array<double, 9> rotation{};  // applied first: p' = rotation * p
  SizeMode size_mode = SizeMode::kAuto;
  double size[3] = {0, 0, 0};        // metres, canonical x/y/z
};

// Errors name the file and line.
bool read_manifest(const std::string& path, std::vector<ManifestEntry>* out, std::string* error);
bool parse_manifest_line(const std::string& line, int line_no, ManifestEntry* e, std::string* error);
bool parse_axis_map(const std::string& s, std::array<double, 9>* M, std::string* error);

// Loads the entry's mesh and brings it to the canonical axes and metric size
// (rotation, axis map, catalog fit); not yet normalised. metric_size gets the
// object's extents in metres. source "pkg:NAME" resolves under cache/NAME,
// "dir:PATH" is a folder (relative paths from base_dir, the manifest's folder).
// mesh "A.sh3f!B.obj" reads B out of the zip A. An ".acc" with a TORCS car
// XML beside it gets its wheels (torcs.h) unless torcs_wheels is false.
bool load_entry_mesh(const ManifestEntry& e, const std::string& cache, const std::string& base_dir,
                     Mesh* out, float metric_size[3], std::string* error, bool torcs_wheels = true);

}  // namespace hbeo::data
