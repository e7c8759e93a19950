#include "build_jobs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "procedural.h"

namespace hbeo::data::build {
namespace {

uint64_t mix_seed(uint64_t seed, uint64_t a, uint64_t b) {
  SplitMix s{seed ^ (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full)};
  s.next();
  return s.next();
}

using ClassIds = std::map<std::string, uint32_t>;

// The manifest's meshes of the selected classes.
void add_real_jobs(const std::vector<ManifestEntry>& entries, const BuildOptions& o, const ClassIds& cid,
                   std::vector<Job>* jobs) {
  for (const auto& e : entries) {
    if (!cid.count(e.cls)) continue;  // class not selected
    Job j{e.name, e.cls, cid.at(e.cls), e.split, Source::kReal, &e, 0,
          e.split == Split::kTest ? o.test_views : o.views_per_object};
    jobs->push_back(j);
  }
}

void add_procedural_jobs(const BuildOptions& o, const ClassIds& cid, std::vector<Job>* jobs) {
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
      jobs->push_back(Job{nm, c, cid.at(c), val ? Split::kVal : Split::kTrain, Source::kProcedural, nullptr,
                          mix_seed(o.seed, 0xABCDull + cid.at(c), uint64_t(i)), o.views_per_procedural});
    }
  }
}

// Stretched copies of the real training meshes, appended after every other job.
bool add_stretch_jobs(const BuildOptions& o, const ClassIds& cid, std::vector<Job>* jobs, std::string* error) {
  if (o.stretch_variants <= 0) return true;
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
  const size_t nreal = jobs->size();
  for (size_t i = 0; i < nreal; ++i) {
    const Job base = (*jobs)[i];  // a copy: push_back below may move jobs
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
      jobs->push_back(std::move(j));
    }
  }
  return true;
}

}  // namespace

bool plan_jobs(const BuildOptions& o, const std::vector<ManifestEntry>& entries, std::vector<Job>* jobs,
               std::string* error) {
  ClassIds cid;
  for (size_t i = 0; i < o.classes.size(); ++i) cid[o.classes[i]] = uint32_t(i);
  add_real_jobs(entries, o, cid, jobs);
  add_procedural_jobs(o, cid, jobs);
  if (!add_stretch_jobs(o, cid, jobs, error)) return false;
  if (jobs->empty()) {
    std::string cl;
    for (const auto& c : o.classes) cl += (cl.empty() ? "" : ",") + c;
    *error = entries.empty()
                 ? "build: nothing to build (empty manifest and no procedural shapes)"
                 : "build: nothing to build: none of the manifest's " + std::to_string(entries.size()) +
                       " rows is of a class in --classes (" + cl + ") and there are no procedural shapes";
    return false;
  }
  return true;
}

Slot run_job(const Job& j, size_t i, const BuildOptions& o, const std::string& base_dir) {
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
    ProceduralOptions po;
    po.table_long_z = o.table_long_z;
    po.version = o.generators;
    ok = generate_shape(j.cls, &g, &m, &err, po);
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
  return s;
}

}  // namespace hbeo::data::build
