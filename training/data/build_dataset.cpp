// build_dataset (pipeline.h) in its steps: options checked, the manifest
// read, the jobs planned (build_jobs.h), the jobs run by worker threads and
// their views collected in job order into a temp file, the final file
// streamed from it, the report counted.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <sys/stat.h>
#include <thread>

#include "build_jobs.h"
#include "hbeo/kernels/adapter.h"
#include "manifest.h"
#include "pipeline.h"

namespace hbeo::data {
namespace {

using build::Job;
using build::Slot;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The options' ranges (the stretch options are checked where they are used).
bool check_options(const BuildOptions& o, std::string* error) {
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
  return true;
}

Dataset dataset_header(const BuildOptions& o) {
  Dataset header;
  header.crop = uint32_t(o.crop);
  header.grid = uint32_t(o.grid);
  header.seed = o.seed;
  header.adapter_margin = o.margin;
  header.adapter_background = -1.0f;
  header.classes = o.classes;
  return header;
}

// Worker threads that take the jobs in turn; take(i) waits for job i's result.
class Workers {
 public:
  Workers(const std::vector<Job>& jobs, const BuildOptions& o, const std::string& base_dir)
      : jobs_(jobs), slots_(jobs.size()) {
    for (int t = 0; t < std::max(1, o.threads); ++t)
      pool_.emplace_back([this, &o, &base_dir] { work(o, base_dir); });
  }
  ~Workers() { finish(true); }

  Slot take(size_t i) {
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait(lk, [&] { return slots_[i].ready; });
    Slot s = std::move(slots_[i]);
    slots_[i] = Slot();
    return s;
  }
  // Joins the threads; with abandon, they start no further job.
  void finish(bool abandon) {
    if (abandon) stop_ = true;
    for (auto& t : pool_)
      if (t.joinable()) t.join();
  }

 private:
  void work(const BuildOptions& o, const std::string& base_dir) {
    for (;;) {
      const size_t i = next_.fetch_add(1);
      if (i >= jobs_.size() || stop_) return;
      Slot s = build::run_job(jobs_[i], i, o, base_dir);
      std::lock_guard<std::mutex> lk(mu_);
      s.ready = true;
      slots_[i] = std::move(s);
      cv_.notify_all();
    }
  }

  const std::vector<Job>& jobs_;
  std::vector<Slot> slots_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::atomic<size_t> next_{0};
  std::atomic<bool> stop_{false};
  std::vector<std::thread> pool_;
};

// One view record in the byte layout of DatasetWriter::add_view; object ids are final here.
void encode_view(uint32_t oid, const View& v, uint8_t* rec) {
  size_t at = 0;
  auto put = [&](uint64_t x, int n) { for (int b = 0; b < n; ++b) rec[at++] = uint8_t(x >> (8 * b)); };
  put(oid, 4);
  for (float a : v.axis_angle) { uint32_t u; std::memcpy(&u, &a, 4); put(u, 4); }
  for (uint16_t d : v.depth) put(d, 2);
}

// The inverse of encode_view; v->depth already has the crop's size.
void decode_view(const uint8_t* rec, View* v) {
  auto get = [&](size_t at, int n) { uint64_t x = 0; for (int b = 0; b < n; ++b) x |= uint64_t(rec[at + b]) << (8 * b); return x; };
  v->object = uint32_t(get(0, 4));
  for (int a = 0; a < 3; ++a) { uint32_t u = uint32_t(get(4 + 4 * a, 4)); std::memcpy(&v->axis_angle[a], &u, 4); }
  for (size_t p = 0; p < v->depth.size(); ++p) v->depth[p] = uint16_t(get(16 + 2 * p, 2));
}

struct Collected {
  std::vector<Object> objects;
  std::vector<uint32_t> view_count;  // per object
  size_t views = 0, skipped = 0;
  std::vector<std::string> sizes, warnings;  // BuildReport's
};

// A manifest object's metric size line (printed unless quiet) and its
// warning when the size is implausible for the class; stretched copies are
// their original's.
void report_size(const Job& j, const Object& ob, bool quiet, Collected* c) {
  if (!j.entry || j.stretch[0] != 1.0 || j.stretch[1] != 1.0 || j.stretch[2] != 1.0) return;
  const double longest = std::max({ob.metric_size[0], ob.metric_size[1], ob.metric_size[2]});
  std::string warning;
  c->sizes.push_back(size_report(*j.entry, longest, &warning));
  if (!quiet) std::fprintf(stderr, "build: %s\n", c->sizes.back().c_str());
  if (!warning.empty()) c->warnings.push_back(warning);
}

// The jobs' results in job order, so the file does not depend on which thread
// finished first: views appended to the temp file tf, objects kept.
bool collect_results(const std::vector<Job>& jobs, const BuildOptions& o, Clock::time_point t0,
                     Workers* workers, FILE* tf, const std::string& tmp, Collected* c, std::string* error) {
  size_t total_views = 0;
  for (const auto& j : jobs) total_views += size_t(j.views);
  auto last = t0;
  const size_t vbytes = view_record_bytes(uint32_t(o.crop));
  std::vector<uint8_t> rec(vbytes);
  for (size_t i = 0; i < jobs.size(); ++i) {
    Slot s = workers->take(i);
    if (!s.ok) {
      if (o.skip_bad && jobs[i].entry) {
        std::fprintf(stderr, "build: skipped %s\n", s.error.c_str());
        ++c->skipped;
        continue;
      }
      *error = "build: " + s.error;
      return false;
    }
    const uint32_t oid = uint32_t(c->objects.size());
    for (const View& v : s.r.views) {
      encode_view(oid, v, rec.data());
      if (std::fwrite(rec.data(), 1, vbytes, tf) != vbytes) {
        *error = "build: write failed on " + tmp + " (disk full?)";
        return false;
      }
    }
    c->views += s.r.views.size();
    report_size(jobs[i], s.r.object, o.quiet, c);
    c->objects.push_back(std::move(s.r.object));
    c->view_count.push_back(uint32_t(s.r.views.size()));
    const auto now = Clock::now();
    if (!o.quiet && (std::chrono::duration<double>(now - last).count() > 5.0 || i + 1 == jobs.size())) {
      last = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = c->views / std::max(el, 1e-9);
      const double eta = (total_views - c->views) / std::max(rate, 1e-9);
      std::fprintf(stderr, "build: %zu/%zu objects, %zu/%zu views, %.0f views/s, elapsed %.0f s, ETA %.0f s\n",
                   i + 1, jobs.size(), c->views, total_views, rate, el, eta);
    }
  }
  return true;
}

// The final file streamed: header and objects, then the views reread from the temp file.
bool write_final(const std::string& out, const Dataset& header, size_t views, const std::string& tmp,
                 std::string* error) {
  DatasetWriter w;
  if (!w.open(out, header, uint32_t(views), error)) return false;
  FILE* rf = std::fopen(tmp.c_str(), "rb");
  if (!rf) {
    *error = "build: cannot reread " + tmp;
    return false;
  }
  const size_t vbytes = view_record_bytes(header.crop);
  std::vector<uint8_t> rec(vbytes);
  View v;
  v.depth.resize(size_t(header.crop) * header.crop);
  for (size_t k = 0; k < views; ++k) {
    if (std::fread(rec.data(), 1, vbytes, rf) != vbytes) {
      std::fclose(rf);
      *error = "build: short read on " + tmp;
      return false;
    }
    decode_view(rec.data(), &v);
    if (!w.add_view(v, error)) {
      std::fclose(rf);
      return false;
    }
  }
  std::fclose(rf);
  std::remove(tmp.c_str());
  return w.close(error);
}

// Lines counting objects and views per class, split and source, appended to *lines.
void add_count_lines(const Dataset& header, const std::vector<uint32_t>& view_count,
                     std::vector<std::string>* lines) {
  const char* so[2] = {"real", "procedural"};
  std::map<std::string, std::pair<size_t, size_t>> counts;
  for (size_t i = 0; i < header.objects.size(); ++i) {
    const Object& ob = header.objects[i];
    const std::string k = header.classes[ob.class_id] + " " + split_name(ob.split) + " " + so[uint32_t(ob.source)];
    counts[k].first += 1;
    counts[k].second += view_count[i];
  }
  for (const auto& kv : counts)
    lines->push_back(kv.first + ": " + std::to_string(kv.second.first) + " objects, " +
                     std::to_string(kv.second.second) + " views");
}

}  // namespace

// The manifest's entries (none without --manifest) with their classes
// checked against --classes and the standard ones, the folder its relative
// paths start from, and the package cache when an entry needs it. *notes
// gets the classes read in another case and the rows left out because their
// class is not in --classes.
bool read_entries(const BuildOptions& o, std::vector<ManifestEntry>* entries, std::string* base_dir,
                  std::vector<std::string>* notes, std::string* error) {
  *base_dir = ".";
  if (!o.manifest.empty()) {
    if (!read_manifest(o.manifest, entries, error)) return false;
    if (!o.extra_manifest.empty()) {
      std::vector<ManifestEntry> more;
      if (!read_manifest(o.extra_manifest, &more, error)) return false;
      for (const auto& e : more)
        if (e.source.rfind("pkg:", 0) != 0) {
          *error = entry_where(e) + ": rows of --extra-manifest must name a pkg: source";
          return false;
        }
      entries->insert(entries->end(), more.begin(), more.end());
    }
    const size_t sl = o.manifest.find_last_of('/');
    if (sl != std::string::npos) *base_dir = o.manifest.substr(0, sl);
    std::vector<std::string> known = o.classes;
    for (const auto& c : standard_classes())
      if (std::find(known.begin(), known.end(), c) == known.end()) known.push_back(c);
    if (!resolve_classes(entries, known, notes, error)) return false;
    std::map<std::string, int> left_out;
    for (const auto& e : *entries)
      if (std::find(o.classes.begin(), o.classes.end(), e.cls) == o.classes.end()) left_out[e.cls]++;
    if (!left_out.empty()) {
      std::string l;
      int n = 0;
      for (const auto& kv : left_out) {
        l += (l.empty() ? "" : ", ") + kv.first + " " + std::to_string(kv.second);
        n += kv.second;
      }
      notes->push_back(o.manifest + ": " + std::to_string(n) + (n == 1 ? " row" : " rows") +
                       " of classes not in --classes left out (" + l + ")");
    }
  }
  bool needs_cache = false;
  for (const auto& e : *entries) needs_cache |= e.source.rfind("pkg:", 0) == 0;
  struct stat st;
  if (needs_cache && (o.cache.empty() || ::stat(o.cache.c_str(), &st) != 0)) {
    *error = "build: package cache '" + o.cache + "' not found (run 'hbeo-data fetch --cache DIR' first)";
    return false;
  }
  return true;
}

bool build_dataset(const BuildOptions& o, BuildReport* rep, std::string* error) {
  const auto t0 = Clock::now();
  if (!check_options(o, error)) return false;
  rep->notes.clear();
  rep->sizes.clear();
  rep->warnings.clear();
  std::vector<ManifestEntry> entries;
  std::string base_dir;
  if (!read_entries(o, &entries, &base_dir, &rep->notes, error)) return false;
  Dataset header = dataset_header(o);
  std::vector<Job> jobs;
  if (!build::plan_jobs(o, entries, &jobs, error)) return false;

  const std::string tmp = o.out + ".views.tmp";
  FILE* tf = std::fopen(tmp.c_str(), "wb");
  if (!tf) {
    *error = "build: cannot write " + tmp;
    return false;
  }
  Collected c;
  bool ok;
  {
    Workers workers(jobs, o, base_dir);
    ok = collect_results(jobs, o, t0, &workers, tf, tmp, &c, error);
    workers.finish(!ok);
  }
  std::fclose(tf);
  if (!ok) {
    std::remove(tmp.c_str());
    return false;
  }
  header.objects = std::move(c.objects);
  if (!write_final(o.out, header, c.views, tmp, error)) return false;

  rep->objects = header.objects.size();
  rep->views = c.views;
  rep->skipped = c.skipped;
  rep->sizes = std::move(c.sizes);
  rep->warnings = std::move(c.warnings);
  rep->seconds = seconds_since(t0);
  add_count_lines(header, c.view_count, &rep->lines);
  return true;
}

}  // namespace hbeo::data
