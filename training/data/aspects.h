// Proportions of a class's shapes (docs/data.md, "Procedural shapes against
// the real meshes"): for each object its canonical extents relative to its
// length along X (the front axis), height y/x and width z/x, and per class
// and kind (the manifest's real meshes of one split, or the procedural
// generator of one version) their quantiles. `hbeo-data aspects` prints
// them. Host only.
#pragma once
#include <string>
#include <vector>

#include "manifest.h"
#include "procedural.h"

namespace hbeo::data {

struct Proportions {
  double height = 0, width = 0;  // y / x and z / x of the canonical extents
};
// From canonical x/y/z extents; false when the length is not positive.
bool proportions_of(const double extents[3], Proportions* p);

struct AspectRow {
  std::string cls, kind;  // kind: "real train", "real val+test", "procedural v1", ...
  size_t count = 0;
  // Quantiles 0, 0.1, 0.5, 0.9, 1 of each ratio.
  double height_q[5] = {0, 0, 0, 0, 0}, width_q[5] = {0, 0, 0, 0, 0};
};
// Quantiles by the nearest-rank rule over the values (sorted here); an empty
// list leaves q zero.
void quantiles5(std::vector<double> v, double q[5]);

struct AspectOptions {
  std::string cache, base_dir;
  std::vector<std::string> classes;  // empty: every class with a generator
  int procedural = 300;              // shapes per class and generator version
  std::vector<int> generator_versions = {1, 2};
  uint64_t seed = 1;
  bool table_long_z = false;
};
// Rows per class: the entries' real meshes of the train split, those of the
// val and test splits together, then one per generator version. A mesh that
// fails to load is an error naming it.
bool aspect_rows(const std::vector<ManifestEntry>& entries, const AspectOptions& o, std::vector<AspectRow>* rows,
                 std::string* error);

// One table, a line per row: class, kind, count, then p10 / median / p90 and
// min .. max of each ratio.
std::string format_aspect_rows(const std::vector<AspectRow>& rows);

}  // namespace hbeo::data
