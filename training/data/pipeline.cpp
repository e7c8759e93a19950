#include "pipeline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <atomic>
#include <cstring>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <condition_variable>
#include <sys/stat.h>
#include <thread>

#include "hbeo/kernels/adapter.h"
#include "manifest.h"
#include "procedural.h"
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
  return {};
}

uint64_t mix_seed(uint64_t seed, uint64_t a, uint64_t b) {
  SplitMix s{seed ^ (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full)};
  s.next();
  return s.next();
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
                         cmask.data(), &info, &sv);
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

namespace {

struct Job {
  std::string name, cls;
  uint32_t class_id;
  Split split;
  Source source;
  const ManifestEntry* entry = nullptr;  // real meshes
  uint64_t gen_seed = 0;                 // procedural shapes
  int views = 0;
  double stretch[3] = {1.0, 1.0, 1.0};   // stretched copies of real meshes
};

struct Slot {
  bool ready = false, ok = false;
  std::string error;
  ObjectResult r;
};

}  // namespace

bool build_dataset(const BuildOptions& o, BuildReport* rep, std::string* error) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.out.empty()) {
    *error = "build: --out FILE is required";
    return false;
  }
  if (o.grid < 4 || o.grid > 64 || o.grid % 4 != 0) {
    *error = "build: --grid must be a multiple of 4 in 4..64 (the runtime's bound)";
    return false;
  }
  if (o.crop < 8 || o.crop > kernels::kAdapterMaxCrop) {
    *error = "build: --crop must be in 8.." + std::to_string(kernels::kAdapterMaxCrop);
    return false;
  }
  if (o.render_res < 16 || o.render_res > kernels::kAdapterMaxHeight) {
    *error = "build: --render-res must be in 16.." + std::to_string(kernels::kAdapterMaxHeight);
    return false;
  }
  if (!(o.sensor_fraction >= 0.0 && o.sensor_fraction <= 1.0)) {
    *error = "build: --sensor-fraction must be in [0, 1]";
    return false;
  }
  if (!(o.sensor_size_m[0] > 0.0 && o.sensor_size_m[1] >= o.sensor_size_m[0])) {
    *error = "build: the sensor size range must be positive and ordered";
    return false;
  }
  std::vector<ManifestEntry> entries;
  std::string base_dir = ".";
  if (!o.manifest.empty()) {
    if (!read_manifest(o.manifest, &entries, error)) return false;
    const size_t sl = o.manifest.find_last_of('/');
    if (sl != std::string::npos) base_dir = o.manifest.substr(0, sl);
  }
  bool needs_cache = false;
  for (const auto& e : entries) needs_cache |= e.source.rfind("pkg:", 0) == 0;
  if (needs_cache && (o.cache.empty() || !exists(o.cache))) {
    *error = "build: package cache '" + o.cache + "' not found (run 'hbeo-data fetch --cache DIR' first)";
    return false;
  }
  Dataset header;
  header.crop = uint32_t(o.crop);
  header.grid = uint32_t(o.grid);
  header.seed = o.seed;
  header.adapter_margin = o.margin;
  header.adapter_background = -1.0f;
  header.classes = o.classes;
  std::map<std::string, uint32_t> cid;
  for (size_t i = 0; i < o.classes.size(); ++i) cid[o.classes[i]] = uint32_t(i);
  std::vector<Job> jobs;
  for (const auto& e : entries) {
    if (!cid.count(e.cls)) continue;  // class not selected
    Job j{e.name, e.cls, cid[e.cls], e.split, Source::kReal, &e, 0,
          e.split == Split::kTest ? o.test_views : o.views_per_object};
    jobs.push_back(j);
  }
  for (const auto& c : o.classes) {
    if (!has_generator(c)) continue;
    int count = o.procedural_per_class;
    for (const auto& pc : o.procedural_counts)
      if (pc.first == c) count = pc.second;
    const int nval = int(count * o.procedural_val_fraction + 0.5);
    for (int i = 0; i < count; ++i) {
      char nm[64];
      std::snprintf(nm, sizeof nm, "proc-%s-%04d", c.c_str(), i);
      // Every k-th shape goes to validation; procedural shapes are never test objects.
      const bool val = nval > 0 && (i % (count / nval)) == 0 && i / (count / nval) < nval;
      jobs.push_back(Job{nm, c, cid[c], val ? Split::kVal : Split::kTrain, Source::kProcedural, nullptr,
                         mix_seed(o.seed, 0xABCDull + cid[c], uint64_t(i)), o.views_per_procedural});
    }
  }
  if (o.stretch_variants > 0) {
    if (!(o.stretch_max >= 1.0 && o.stretch_max <= 4.0)) {
      *error = "build: --stretch-max must be in [1, 4]";
      return false;
    }
    for (const auto& c : o.stretch_classes)
      if (!cid.count(c)) {
        *error = "build: --stretch-classes names '" + c + "', which is not one of --classes";
        return false;
      }
    const double log_max = std::log(o.stretch_max);
    const size_t nreal = jobs.size();
    for (size_t i = 0; i < nreal; ++i) {
      const Job base = jobs[i];  // a copy: push_back below may move jobs
      if (base.source != Source::kReal || base.split != Split::kTrain) continue;
      if (!o.stretch_classes.empty() &&
          std::find(o.stretch_classes.begin(), o.stretch_classes.end(), base.cls) == o.stretch_classes.end())
        continue;
      for (int k = 1; k <= o.stretch_variants; ++k) {
        Job j = base;
        j.name = base.name + "~s" + std::to_string(k);
        j.views = o.stretch_views;
        SplitMix g{mix_seed(o.seed, 0x57E7C4ull + uint64_t(i), uint64_t(k))};
        for (double& f : j.stretch) f = std::exp(log_max * (2.0 * g.uniform() - 1.0));
        jobs.push_back(std::move(j));
      }
    }
  }
  if (jobs.empty()) {
    *error = "build: nothing to build (empty manifest and no procedural shapes)";
    return false;
  }
  size_t total_views = 0;
  for (const auto& j : jobs) total_views += size_t(j.views);

  const std::string tmp = o.out + ".views.tmp";
  FILE* tf = std::fopen(tmp.c_str(), "wb");
  if (!tf) {
    *error = "build: cannot write " + tmp;
    return false;
  }
  std::vector<Slot> slots(jobs.size());
  std::mutex mu;
  std::condition_variable cv;
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  auto worker = [&]() {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= jobs.size() || stop) return;
      const Job& j = jobs[i];
      Slot s;
      Mesh m;
      float metric[3] = {1, 1, 1};
      std::string err;
      bool ok;
      if (j.entry) {
        ok = load_entry_mesh(*j.entry, o.cache, base_dir, &m, metric, &err, o.torcs_wheels);
        if (ok && (j.stretch[0] != 1.0 || j.stretch[1] != 1.0 || j.stretch[2] != 1.0)) {
          for (size_t k = 0; k < m.v.size(); ++k) m.v[k] = float(m.v[k] * j.stretch[k % 3]);
          for (int a = 0; a < 3; ++a) metric[a] = float(metric[a] * j.stretch[a]);
        }
      } else {
        SplitMix g{j.gen_seed};
        ok = generate_shape(j.cls, &g, &m, &err);
      }
      if (ok) ok = render_object(m, o, mix_seed(o.seed, 0x5EEDull, uint64_t(i)), j.views, &s.r, &err);
      if (ok && !j.entry) {
        // Procedural shapes have no metric size; keep their canonical extents.
        Aabb b;
        mesh_bounds(m, &b, &err);
        const double longest = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
        for (int k = 0; k < 3; ++k) metric[k] = float((b.hi[k] - b.lo[k]) / longest);
      }
      s.ok = ok;
      s.error = err.rfind(j.name + ": ", 0) == 0 ? err : j.name + ": " + err;
      s.r.object.name = j.name;
      s.r.object.class_id = j.class_id;
      s.r.object.split = j.split;
      s.r.object.source = j.source;
      for (int k = 0; k < 3; ++k) s.r.object.metric_size[k] = metric[k];
      std::lock_guard<std::mutex> lk(mu);
      s.ready = true;
      slots[i] = std::move(s);
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, o.threads); ++t) pool.emplace_back(worker);

  // Results are consumed in job order, so the file does not depend on which
  // thread finished first.
  std::vector<Object> objects;
  std::vector<uint32_t> view_count;
  size_t views_done = 0, skipped = 0;
  bool failed = false;
  auto last = t0;
  const size_t vbytes = view_record_bytes(header.crop);
  std::vector<uint8_t> rec(vbytes);
  for (size_t i = 0; i < jobs.size() && !failed; ++i) {
    Slot s;
    {
      std::unique_lock<std::mutex> lk(mu);
      cv.wait(lk, [&] { return slots[i].ready; });
      s = std::move(slots[i]);
      slots[i] = Slot();
    }
    if (!s.ok) {
      if (o.skip_bad && jobs[i].entry) {
        std::fprintf(stderr, "build: skipped %s\n", s.error.c_str());
        ++skipped;
        continue;
      }
      *error = "build: " + s.error;
      failed = true;
      break;
    }
    const uint32_t oid = uint32_t(objects.size());
    for (const View& v : s.r.views) {
      // Same byte layout as DatasetWriter::add_view; object ids are final here.
      size_t at = 0;
      auto put = [&](uint64_t x, int n) { for (int b = 0; b < n; ++b) rec[at++] = uint8_t(x >> (8 * b)); };
      put(oid, 4);
      for (float a : v.axis_angle) { uint32_t u; std::memcpy(&u, &a, 4); put(u, 4); }
      for (uint16_t d : v.depth) put(d, 2);
      if (std::fwrite(rec.data(), 1, vbytes, tf) != vbytes) {
        *error = "build: write failed on " + tmp + " (disk full?)";
        failed = true;
        break;
      }
    }
    views_done += s.r.views.size();
    objects.push_back(std::move(s.r.object));
    view_count.push_back(uint32_t(s.r.views.size()));
    const auto now = std::chrono::steady_clock::now();
    if (!o.quiet && (std::chrono::duration<double>(now - last).count() > 5.0 || i + 1 == jobs.size())) {
      last = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = views_done / std::max(el, 1e-9);
      const double eta = (total_views - views_done) / std::max(rate, 1e-9);
      std::fprintf(stderr, "build: %zu/%zu objects, %zu/%zu views, %.0f views/s, elapsed %.0f s, ETA %.0f s\n",
                   i + 1, jobs.size(), views_done, total_views, rate, el, eta);
    }
  }
  stop = failed;
  for (auto& t : pool) t.join();
  std::fclose(tf);
  if (failed) {
    std::remove(tmp.c_str());
    return false;
  }
  header.objects = std::move(objects);
  // Stream the final file: header and objects, then the views from the temp file.
  DatasetWriter w;
  if (!w.open(o.out, header, uint32_t(views_done), error)) return false;
  FILE* rf = std::fopen(tmp.c_str(), "rb");
  if (!rf) {
    *error = "build: cannot reread " + tmp;
    return false;
  }
  View v;
  v.depth.resize(size_t(header.crop) * header.crop);
  for (size_t k = 0; k < views_done; ++k) {
    if (std::fread(rec.data(), 1, vbytes, rf) != vbytes) {
      std::fclose(rf);
      *error = "build: short read on " + tmp;
      return false;
    }
    auto get = [&](size_t at, int n) { uint64_t x = 0; for (int b = 0; b < n; ++b) x |= uint64_t(rec[at + b]) << (8 * b); return x; };
    v.object = uint32_t(get(0, 4));
    for (int a = 0; a < 3; ++a) { uint32_t u = uint32_t(get(4 + 4 * a, 4)); std::memcpy(&v.axis_angle[a], &u, 4); }
    for (size_t p = 0; p < v.depth.size(); ++p) v.depth[p] = uint16_t(get(16 + 2 * p, 2));
    if (!w.add_view(v, error)) {
      std::fclose(rf);
      return false;
    }
  }
  std::fclose(rf);
  std::remove(tmp.c_str());
  if (!w.close(error)) return false;

  rep->objects = header.objects.size();
  rep->views = views_done;
  rep->skipped = skipped;
  rep->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const char* sp[3] = {"train", "val", "test"};
  const char* so[2] = {"real", "procedural"};
  std::map<std::string, std::pair<size_t, size_t>> counts;
  for (size_t i = 0; i < header.objects.size(); ++i) {
    const Object& ob = header.objects[i];
    const std::string k = header.classes[ob.class_id] + " " + sp[uint32_t(ob.split)] + " " + so[uint32_t(ob.source)];
    counts[k].first += 1;
    counts[k].second += view_count[i];
  }
  for (const auto& kv : counts)
    rep->lines.push_back(kv.first + ": " + std::to_string(kv.second.first) + " objects, " +
                         std::to_string(kv.second.second) + " views");
  return true;
}

}  // namespace hbeo::data
