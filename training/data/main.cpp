// hbeo-data: fetch mesh packages, build the training dataset, inspect it.
//   hbeo-data fetch --cache DIR
//   hbeo-data build --manifest M [--cache DIR] --out FILE [options]
//   hbeo-data aspects --manifest M [--cache DIR] [options]
//   hbeo-data info FILE
//   hbeo-data preview FILE OUT.png [--objects 24] [--views 8] [--scale 2]
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <algorithm>
#include <vector>

#include "aspects.h"
#include "dataset.h"
#include "pipeline.h"
#include "preview.h"

using namespace hbeo::data;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage:\n"
               "  hbeo-data fetch --cache DIR\n"
               "  hbeo-data build --manifest M [--extra-manifest M2] [--cache DIR] --out FILE [--seed S]\n"
               "      [--grid 32] [--crop 64]\n"
               "      [--render-res 160] [--margin 0.1] [--views-per-object 200] [--test-views 100]\n"
               "      [--procedural 300] [--procedural-counts table=150,bed=150] [--views-per-procedural 120]\n"
               "      [--classes car,airplane,...]\n"
               "      [--sensor-fraction 0] [--sensor-rectify] [--table-long-z] [--generators 1]\n"
               "      [--stretch-variants 0] [--stretch-max 1.25] [--stretch-views 100]\n"
               "      [--stretch-classes car,airplane,...]\n"
               "      [--threads 2] [--skip-bad] [--quiet] [--no-torcs-wheels]\n"
               "      (--cache: the fetch folder, needed only for the manifest's pkg: sources)\n"
               "  hbeo-data aspects --manifest M [--extra-manifest M2] [--cache DIR] [--procedural 300]\n"
               "      [--classes car,...]\n"
               "      [--seed 1] [--table-long-z]\n"
               "  hbeo-data info FILE\n"
               "  hbeo-data preview FILE OUT.png [--objects 24] [--views 8] [--scale 2]\n");
  return 2;
}

bool to_int(const std::string& s, long lo, long hi, long* v) {
  char* end = nullptr;
  const long x = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end || x < lo || x > hi) return false;
  *v = x;
  return true;
}

bool to_double(const std::string& s, double lo, double hi, double* v) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (s.empty() || *end || !(x >= lo && x <= hi)) return false;
  *v = x;
  return true;
}

// "a,b,,c" -> {a, b, c}.
void split_list(const std::string& s, std::vector<std::string>* out) {
  out->clear();
  std::string cur;
  for (char ch : s + ",") {
    if (ch == ',') {
      if (!cur.empty()) out->push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string cmd = argv[1];
  std::map<std::string, std::string> kv;
  std::vector<std::string> pos;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--skip-bad" || a == "--quiet" || a == "--no-torcs-wheels" || a == "--sensor-rectify" ||
        a == "--table-long-z") {
      kv[a] = "1";
    } else if (a.rfind("--", 0) == 0) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "hbeo-data: %s needs a value\n", a.c_str());
        return 2;
      }
      kv[a] = argv[++i];
    } else {
      pos.push_back(a);
    }
  }
  std::string error;
  if (cmd == "fetch") {
    FetchOptions o;
    o.cache = kv["--cache"];
    if (!fetch_packages(o, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    return 0;
  }
  if (cmd == "aspects") {
    // Proportions of the real meshes against the procedural generators (aspects.h, docs/data.md).
    if (!pos.empty() || !kv.count("--manifest")) return usage();
    for (const auto& k : kv) {
      static const char* known[] = {"--manifest", "--extra-manifest", "--cache", "--procedural", "--classes",
                                    "--seed", "--table-long-z"};
      bool ok = false;
      for (const char* n : known) ok |= k.first == n;
      if (!ok) {
        std::fprintf(stderr, "hbeo-data: aspects: unknown option %s\n", k.first.c_str());
        return 2;
      }
    }
    BuildOptions bo;  // the build's manifest reading: the same rows, paths and checks
    bo.manifest = kv["--manifest"];
    bo.extra_manifest = kv["--extra-manifest"];
    bo.cache = kv["--cache"];
    AspectOptions ao;
    ao.cache = bo.cache;
    if (kv.count("--classes")) split_list(kv["--classes"], &ao.classes);
    if (!ao.classes.empty()) bo.classes = ao.classes;
    std::vector<ManifestEntry> entries;
    std::vector<std::string> notes;
    if (!read_entries(bo, &entries, &ao.base_dir, &notes, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    for (const auto& n : notes) std::fprintf(stderr, "hbeo-data: note: %s\n", n.c_str());
    ao.table_long_z = kv.count("--table-long-z") > 0;
    long n = ao.procedural;
    if (kv.count("--procedural") && !to_int(kv["--procedural"], 1, 100000, &n)) return usage();
    ao.procedural = int(n);
    if (kv.count("--seed")) ao.seed = std::strtoull(kv["--seed"].c_str(), nullptr, 10);
    std::vector<AspectRow> rows;
    if (!aspect_rows(entries, ao, &rows, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    std::fputs(format_aspect_rows(rows).c_str(), stdout);
    return 0;
  }
  if (cmd == "info") {
    if (pos.size() != 1) return usage();
    Dataset ds;
    if (!read_dataset(pos[0], &ds, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    std::printf("crop %u grid %u seed %llu classes %zu objects %zu views %zu\n", ds.crop, ds.grid,
                (unsigned long long)ds.seed, ds.classes.size(), ds.objects.size(), ds.views.size());
    std::map<std::string, std::pair<size_t, size_t>> c;
    std::vector<size_t> per(ds.objects.size(), 0);
    for (const auto& v : ds.views) per[v.object]++;
    const char* so[2] = {"real", "procedural"};
    for (size_t i = 0; i < ds.objects.size(); ++i) {
      const auto& o = ds.objects[i];
      auto& e = c[ds.classes[o.class_id] + " " + split_name(o.split) + " " + so[uint32_t(o.source)]];
      e.first++;
      e.second += per[i];
    }
    for (const auto& e : c) std::printf("%-28s %6zu objects %8zu views\n", e.first.c_str(), e.second.first, e.second.second);
    return 0;
  }
  if (cmd == "preview") {
    // A labelled montage for eyeballing axes and crops (preview.h, docs/data.md).
    if (pos.size() != 2) return usage();
    Dataset ds;
    if (!read_dataset(pos[0], &ds, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    long nobj = 24, nview = 8, scale = 2;
    if (kv.count("--objects") && !to_int(kv["--objects"], 1, 1000, &nobj)) return usage();
    if (kv.count("--views") && !to_int(kv["--views"], 1, 100, &nview)) return usage();
    if (kv.count("--scale") && !to_int(kv["--scale"], 1, 8, &scale)) return usage();
    PreviewOptions po;
    po.objects = int(nobj);
    po.views = int(nview);
    po.scale = int(scale);
    std::vector<std::string> rows;
    if (!write_preview(ds, pos[1], po, &rows, &error)) {
      std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
      return 1;
    }
    for (size_t r = 0; r < rows.size(); ++r) std::printf("row %zu: %s\n", r, rows[r].c_str());
    return 0;
  }
  if (cmd != "build") return usage();
  BuildOptions o;
  o.manifest = kv["--manifest"];
  o.extra_manifest = kv["--extra-manifest"];
  if (!o.extra_manifest.empty() && o.manifest.empty()) {
    std::fprintf(stderr, "hbeo-data: --extra-manifest needs --manifest\n");
    return 2;
  }
  o.cache = kv["--cache"];
  o.out = kv["--out"];
  o.skip_bad = kv.count("--skip-bad") > 0;
  o.quiet = kv.count("--quiet") > 0;
  o.torcs_wheels = kv.count("--no-torcs-wheels") == 0;
  o.sensor_rectify = kv.count("--sensor-rectify") > 0;
  o.table_long_z = kv.count("--table-long-z") > 0;
  struct IntOpt { const char* name; int* dst; long lo, hi; };
  const IntOpt ints[] = {{"--grid", &o.grid, 4, 64},
                         {"--crop", &o.crop, 8, 128},
                         {"--render-res", &o.render_res, 16, 1024},
                         {"--views-per-object", &o.views_per_object, 0, 100000},
                         {"--test-views", &o.test_views, 0, 100000},
                         {"--procedural", &o.procedural_per_class, 0, 100000},
                         {"--views-per-procedural", &o.views_per_procedural, 0, 100000},
                         {"--stretch-variants", &o.stretch_variants, 0, 64},
                         {"--stretch-views", &o.stretch_views, 1, 100000},
                         {"--threads", &o.threads, 1, 64},
                         {"--generators", &o.generators, 1, 2}};
  for (const auto& io : ints) {
    if (!kv.count(io.name)) continue;
    long v;
    if (!to_int(kv[io.name], io.lo, io.hi, &v)) {
      std::fprintf(stderr, "hbeo-data: %s must be an integer in %ld..%ld\n", io.name, io.lo, io.hi);
      return 2;
    }
    *io.dst = int(v);
  }
  if (kv.count("--seed")) o.seed = std::strtoull(kv["--seed"].c_str(), nullptr, 10);
  if (kv.count("--margin")) o.margin = std::strtof(kv["--margin"].c_str(), nullptr);
  struct DoubleOpt { const char* name; double* dst; double lo, hi; };
  const DoubleOpt doubles[] = {{"--sensor-fraction", &o.sensor_fraction, 0.0, 1.0},
                               {"--stretch-max", &o.stretch_max, 1.0, 4.0}};
  for (const auto& d : doubles) {
    if (!kv.count(d.name)) continue;
    if (!to_double(kv[d.name], d.lo, d.hi, d.dst)) {
      std::fprintf(stderr, "hbeo-data: %s must be a number in [%g, %g]\n", d.name, d.lo, d.hi);
      return 2;
    }
  }
  if (kv.count("--procedural-counts")) {  // e.g. table=150,bed=150
    std::string s = kv["--procedural-counts"] + ",", cur;
    for (char ch : s) {
      if (ch != ',') {
        cur += ch;
        continue;
      }
      const size_t eq = cur.find('=');
      long n;
      if (eq == std::string::npos || !to_int(cur.substr(eq + 1), 0, 100000, &n)) {
        std::fprintf(stderr, "hbeo-data: --procedural-counts wants class=N,class=N\n");
        return 2;
      }
      o.procedural_counts.emplace_back(cur.substr(0, eq), int(n));
      cur.clear();
    }
  }
  if (kv.count("--classes")) split_list(kv["--classes"], &o.classes);
  if (kv.count("--stretch-classes")) split_list(kv["--stretch-classes"], &o.stretch_classes);
  for (const auto& k : kv) {
    static const char* known[] = {"--manifest", "--extra-manifest", "--cache", "--out", "--seed", "--margin", "--classes",
                                  "--skip-bad", "--quiet", "--grid", "--crop", "--render-res",
                                  "--views-per-object", "--test-views", "--procedural",
                                  "--views-per-procedural", "--threads", "--procedural-counts",
                                  "--sensor-fraction", "--no-torcs-wheels", "--stretch-variants",
                                  "--sensor-rectify", "--table-long-z", "--generators",
                                  "--stretch-max", "--stretch-views", "--stretch-classes"};
    bool ok = false;
    for (const char* n : known) ok |= k.first == n;
    if (!ok) {
      std::fprintf(stderr, "hbeo-data: unknown option %s\n", k.first.c_str());
      return 2;
    }
  }
  BuildReport rep;
  if (!build_dataset(o, &rep, &error)) {
    std::fprintf(stderr, "hbeo-data: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s: %zu objects, %zu views, %zu skipped, %.1f s\n", o.out.c_str(), rep.objects, rep.views,
              rep.skipped, rep.seconds);
  for (const auto& l : rep.lines) std::printf("  %s\n", l.c_str());
  for (const auto& n : rep.notes) std::fprintf(stderr, "hbeo-data: note: %s\n", n.c_str());
  for (const auto& w : rep.warnings) std::fprintf(stderr, "hbeo-data: warning: %s\n", w.c_str());
  return 0;
}
