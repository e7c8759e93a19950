// The two commands of hbeo-data: fetch (Debian packages into a cache folder)
// and build (manifest + procedural shapes -> dataset file, dataset.h).
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dataset.h"
#include "manifest.h"
#include "mesh.h"
#include "sensor.h"

namespace hbeo::data {

struct FetchOptions {
  std::string cache;
  std::vector<std::string> packages = {"sweethome3d-furniture", "torcs-data", "flightgear-data-ai", "sweethome3d",
                                       "trigger-rally-data", "morse-simulator-data"};
};
// Resumable: a package whose folder holds the .hbeo-extracted marker is skipped,
// a downloaded .deb is not downloaded again.
bool fetch_packages(const FetchOptions& o, std::string* error);

struct BuildOptions {
  std::string manifest, cache, out;
  // More rows after the manifest's, same format (--extra-manifest; docs/data.md).
  std::string extra_manifest;
  uint64_t seed = 1;
  int grid = 32, crop = 64;
  int render_res = 160;          // pixels across the ortho window
  double window = 1.8;           // object units; the unit cube's diagonal is 1.73
  float margin = 0.1f;
  int views_per_object = 200;    // real train/val objects
  int test_views = 100;          // real test objects
  int procedural_per_class = 300;
  std::vector<std::pair<std::string, int>> procedural_counts;  // per-class overrides
  int views_per_procedural = 120;
  double procedural_val_fraction = 0.1;
  std::vector<std::string> classes = {"car", "airplane", "sofa", "chair", "table", "bed"};
  // Share of the views seen by the sensor model's pinhole camera (sensor.h:
  // perspective, placement, depth noise, mask jitter, the adapter's crop)
  // instead of the orthographic one; the label is then the pose in the crop's
  // virtual camera. The object's metric size (largest extent) is drawn
  // log-uniform in sensor_size_m.
  double sensor_fraction = 0.0;
  double sensor_size_m[2] = {0.3, 5.0};
  // Sensor views rectified (kernels::rectify_view after the adapter), the
  // crop the runtime's network reads with Options::rectify (its default);
  // false: the adapter's own pinhole crop, as hbeo-v1s .. hbeo-v1swx16 were
  // built.
  bool sensor_rectify = false;
  // Procedural tables with their long side along Z (the front, +X, is a long
  // side), as the manifest's real tables are (docs/data.md, "The procedural
  // tables disagree ..."); false: along X, as every dataset of the committed
  // models was built.
  bool table_long_z = false;
  // Procedural generator version (procedural.h ProceduralOptions::version):
  // 1 as every dataset of the committed models was built, 2 the wider
  // generators (docs/data.md).
  int generators = 1;
  SensorParams sensor;
  int threads = 2;
  bool skip_bad = false;         // skip real meshes that fail to load instead of failing
  // TORCS cars get their wheels from the car XML (torcs.h); false builds the
  // wheel-less bodies, as hbeo-v1 and hbeo-v1s were built.
  bool torcs_wheels = true;
  // Stretched copies of the real training meshes (never val or test): each
  // real train object of stretch_classes (empty: every class) gets
  // stretch_variants more objects, the mesh scaled per canonical axis by a
  // factor drawn log-uniform in [1/stretch_max, stretch_max] before it is
  // normalised, each with stretch_views views. They are appended after all
  // other objects, so the rest of the file is the same bytes as without them.
  int stretch_variants = 0;
  double stretch_max = 1.25;
  int stretch_views = 100;
  std::vector<std::string> stretch_classes;
  bool quiet = false;
};

struct BuildReport {
  size_t objects = 0, views = 0, skipped = 0;
  double seconds = 0;
  std::vector<std::string> lines;  // per class and split counts
  // Manifest notes (a class read in another case, rows of classes not in
  // --classes left out), one line per real object with its metric size
  // (longest extent, manifest.h size_report), and the size warnings (a size
  // outside its class's plausible range).
  std::vector<std::string> notes, sizes, warnings;
};

bool build_dataset(const BuildOptions& o, BuildReport* report, std::string* error);

// The first step of build_dataset: the rows of o.manifest and
// o.extra_manifest (none without --manifest), their classes checked against
// o.classes and the standard ones, the folder the manifest's relative paths
// start from (*base_dir), and the package cache checked when a row needs it.
// *notes gets the classes read in another case and the rows left out because
// their class is not in o.classes.
bool read_entries(const BuildOptions& o, std::vector<ManifestEntry>* entries, std::string* base_dir,
                  std::vector<std::string>* notes, std::string* error);

// One object, end to end (mesh already in canonical axes): normalise,
// voxelize, render n views with seeds from rng_seed. Exposed for tests.
struct ObjectResult {
  Object object;
  std::vector<View> views;
};
bool render_object(const Mesh& canonical_axes_mesh, const BuildOptions& o, uint64_t rng_seed, int n_views,
                   ObjectResult* r, std::string* error);

}  // namespace hbeo::data
