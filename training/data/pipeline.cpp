#include "pipeline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sys/stat.h>

#include "hbeo/kernels/adapter.h"
#include "render.h"
#include "sensor.h"
#include "voxelize.h"

namespace hbeo::data {
namespace {

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

// Only the folders the pipeline reads: xz decompression dominates, so the
// extract is limited to meshes, catalogs and licences.
std::vector<std::string> extract_patterns(const std::string& pkg) {
  if (pkg == "sweethome3d-furniture") return {"./usr/share/sweethome3d/furniture/*", "./usr/share/doc/*"};
  if (pkg == "torcs-data") return {"./usr/share/games/torcs/cars/*", "./usr/share/games/torcs/wheels/*", "./usr/share/doc/*"};
  if (pkg == "flightgear-data-ai") return {"./usr/share/games/flightgear/AI/Aircraft/*", "./usr/share/doc/*"};
  // The application: its jar holds the default furniture catalog's models.
  if (pkg == "sweethome3d") return {"./usr/share/sweethome3d/sweethome3d.jar", "./usr/share/doc/*"};
  if (pkg == "trigger-rally-data") return {"./usr/share/games/trigger-rally/data.zip", "./usr/share/doc/*"};
  // MORSE's Blender scenes: only the two whose objects the extra manifest
  // reads (assimp crashes on some of the others).
  if (pkg == "morse-simulator-data")
    return {"./usr/share/morse/data/props/furnitures.blend",
            "./usr/share/morse/data/environments/tum_kitchen/tum_kitchen.blend", "./usr/share/doc/*"};
  return {};
}

}  // namespace

bool fetch_packages(const FetchOptions& o, std::string* error) {
  if (o.cache.empty()) {
    *error = "fetch: --cache DIR is required";
    return false;
  }
  if (std::system(("mkdir -p " + quote(o.cache)).c_str()) != 0 || !exists(o.cache)) {
    *error = "fetch: cannot create cache folder " + o.cache;
    return false;
  }
  for (const std::string& pkg : o.packages) {
    const std::string dir = o.cache + "/" + pkg;
    if (exists(dir + "/.hbeo-extracted")) {
      std::fprintf(stderr, "fetch: %s already extracted, skipped\n", pkg.c_str());
      continue;
    }
    const std::string find_deb = "ls " + quote(o.cache) + "/" + pkg + "_*.deb >/dev/null 2>&1";
    if (std::system(find_deb.c_str()) != 0) {
      std::fprintf(stderr, "fetch: downloading %s\n", pkg.c_str());
      const std::string cmd = "cd " + quote(o.cache) + " && apt-get download " + quote(pkg);
      if (std::system(cmd.c_str()) != 0 || std::system(find_deb.c_str()) != 0) {
        *error = "fetch: 'apt-get download " + pkg + "' failed: archive unreachable or package unknown "
                 "(a fresh machine needs 'apt-get update'; or place " + pkg + "_*.deb in " + o.cache + ")";
        return false;
      }
    } else {
      std::fprintf(stderr, "fetch: %s .deb present, not downloaded again\n", pkg.c_str());
    }
    std::fprintf(stderr, "fetch: extracting %s\n", pkg.c_str());
    std::string pats;
    for (const auto& p : extract_patterns(pkg)) pats += " " + quote(p);
    const std::string cmd = "rm -rf " + quote(dir) + " && mkdir -p " + quote(dir) + " && dpkg-deb --fsys-tarfile " +
                            quote(o.cache) + "/" + pkg + "_*.deb | tar -x -C " + quote(dir) +
                            (pats.empty() ? std::string() : " --wildcards" + pats);
    if (std::system(cmd.c_str()) != 0) {
      *error = "fetch: extracting " + pkg + " failed (corrupt .deb? delete it and retry)";
      return false;
    }
    if (std::system(("touch " + quote(dir + "/.hbeo-extracted")).c_str()) != 0) {
      *error = "fetch: cannot write the marker in " + dir;
      return false;
    }
  }
  return true;
}

bool render_object(const Mesh& in, const BuildOptions& o, uint64_t rng_seed, int n_views, ObjectResult* r,
                   std::string* error) {
  Mesh m = in;
  double ext[3];
  if (!normalize_canonical(&m, ext, error)) return false;
  std::vector<uint8_t> occ;
  VoxelStats vs;
  if (!voxelize_solid(m, o.grid, &occ, &vs, error)) return false;
  r->object.voxels = pack_voxels(occ);
  OrthoRenderer ren;
  if (!ren.set_mesh(m, error)) return false;
  const int res = o.render_res;
  std::vector<float> depth(size_t(res) * res), crop(size_t(o.crop) * o.crop);
  std::vector<uint8_t> mask(size_t(res) * res), cmask(size_t(o.crop) * o.crop);
  SplitMix rng{rng_seed};
  r->views.clear();
  r->views.reserve(size_t(n_views));
  kernels::Camera cam{float(res / o.window), float(res / o.window), 0.0f, 0.0f, 1};
  kernels::AdapterParams ap;
  ap.crop = o.crop;
  ap.margin = o.margin;
  ap.background = -1.0f;
  // Sensor views draw from their own stream, so sensor_fraction = 0 leaves
  // every ortho view as it was.
  SplitMix srng{rng_seed ^ 0x5E4502B1A5EDull};
  std::unique_ptr<PinholeRenderer> pin;
  SensorBuffers sbuf;
  double max_extent = 0.0;  // of the normalised mesh (about 1 unit)
  if (o.sensor_fraction > 0.0) {
    for (int a = 0; a < 3; ++a) {
      double lo = 1e300, hi = -1e300;
      for (size_t k = size_t(a); k < m.v.size(); k += 3)
        lo = std::min(lo, double(m.v[k])), hi = std::max(hi, double(m.v[k]));
      max_extent = std::max(max_extent, hi - lo);
    }
    pin = std::make_unique<PinholeRenderer>();
    if (!pin->set_mesh(m, error)) return false;
    sbuf.resize(o.sensor);
  }
  for (int i = 0; i < n_views; ++i) {
    const bool sensor = o.sensor_fraction > 0.0 && srng.uniform() < o.sensor_fraction;
    // A view whose silhouette is degenerate (e.g. a flat part seen edge-on) is
    // redrawn; the draw count is bounded so a bad mesh cannot loop forever.
    bool done = false;
    for (int attempt = 0; attempt < 20 && !done; ++attempt) {
      const ViewAngles a = sample_view(&rng);
      auto R = view_rotation(a);
      kernels::AdapterInfo info;
      bool ok;
      if (!sensor) {
        ren.render(R, res, o.window, depth.data(), mask.data());
        kernels::DepthImage img;
        img.width = res;
        img.height = res;
        img.depth_m = depth.data();
        img.mask = mask.data();
        ok = kernels::adapt_view(img, cam, ap, crop.data(), cmask.data(), &info) == Status::kOk;
      } else {
        // Metric size (largest extent) log-uniform in sensor_size_m: it sets
        // the distance, so the noise, relative to the object.
        const double lo = o.sensor_size_m[0], hi = o.sensor_size_m[1];
        const double scale = lo * std::pow(hi / lo, srng.uniform()) / max_extent;
        SensorView sv;
        ok = sensor_view(o.sensor, *pin, m, R.data(), scale, &srng, srng.next(), &sbuf, ap, crop.data(),
                         cmask.data(), &info, &sv, o.sensor_rectify);
        // The label is the pose in the crop's virtual camera: ray_R^T R.
        if (ok) R = crop_frame_rotation(info.ray_R, R);
      }
      if (!ok) continue;
      View v;
      axis_angle_from_rotation(R, v.axis_angle);
      v.depth.resize(crop.size());
      for (size_t k = 0; k < crop.size(); ++k) v.depth[k] = cmask[k] ? encode_depth(crop[k]) : 0;
      r->views.push_back(std::move(v));
      done = true;
    }
    if (!done) {
      *error = "20 draws in a row gave no usable silhouette";
      return false;
    }
  }
  return true;
}

}  // namespace hbeo::data
