// The jobs of build_dataset (pipeline.h), one per object of the file: which
// objects (the manifest's meshes, procedural shapes, stretched copies of the
// real training meshes) in the file's order, and one job run end to end.
// Internal to hbeo-data.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "manifest.h"
#include "pipeline.h"

namespace hbeo::data::build {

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

// Every object to build, in the file's order; jobs point into entries.
// Errors: bad stretch options, nothing to build.
bool plan_jobs(const BuildOptions& o, const std::vector<ManifestEntry>& entries, std::vector<Job>* jobs,
               std::string* error);

// Job i (its index seeds the views) end to end: mesh loaded (and stretched)
// or generated, voxelised and rendered, labelled; !ok with the error.
Slot run_job(const Job& j, size_t i, const BuildOptions& o, const std::string& base_dir);

}  // namespace hbeo::data::build
