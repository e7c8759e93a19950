// hbeo-library: a model file with a shape library (docs/runtime.md, "Shape
// retrieval"; docs/weights-format.md, tensors library.bits and
// library.class): the manifest's objects of one split, voxelized into the
// model's grid as the training targets are, one exemplar each.
//   hbeo-library --manifest M [--cache DIR] [--split train] [--classes a,b]
//                --model IN.hbw --out OUT.hbw
// A library already in IN.hbw is replaced. Exit codes: 0 ok, 1 refused.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "codegen.h"
#include "library.h"
#include "run.h"
#include "weights_file.h"

int main(int argc, char** argv) {
  CLI::App app{"hbeo-library: write a shape library of a manifest's objects into a copy of a model file"};
  std::string manifest, cache, split = "train", model, out;
  std::vector<std::string> classes;
  app.add_option("--manifest", manifest, "object manifest (training/manifest/*.tsv)")->required();
  app.add_option("--cache", cache, "package cache of hbeo-data fetch");
  app.add_option("--split", split, "the manifest split whose objects become exemplars")
      ->check(CLI::IsMember({"train", "val", "test"}))
      ->capture_default_str();
  app.add_option("--classes", classes, "classes to take (default: every class of the model)")->delimiter(',');
  app.add_option("--model", model, "model file (.hbw)")->required();
  app.add_option("--out", out, "model file to write, with the library")->required();
  CLI11_PARSE(app, argc, argv);

  namespace cg = hbeo::codegen;
  std::string err;
  cg::WeightsFile wf;
  if (!cg::read_weights(model, &wf, &err)) {
    std::fprintf(stderr, "hbeo-library: %s: %s\n", model.c_str(), err.c_str());
    return 1;
  }
  // Without an earlier library, then checked as the runtime will see it.
  std::vector<cg::Tensor> kept;
  for (auto& t : wf.tensors)
    if (t.name != "library.bits" && t.name != "library.class") kept.push_back(std::move(t));
  wf.tensors = std::move(kept);
  auto lm = std::make_unique<cg::LoadedModel>();
  if (!cg::load_model(wf, "m", lm.get(), &err)) {
    std::fprintf(stderr, "hbeo-library: %s: %s\n", model.c_str(), err.c_str());
    return 1;
  }
  const hbeo::ModelDesc& m = lm->desc;
  if (classes.empty())
    for (int i = 0; i < m.n_classes; ++i) classes.push_back(m.class_names[i]);
  hbeo::data::Split sp;
  hbeo::data::parse_split(split, &sp);
  hbeo::eval::LoadedObjects objs;
  if (!hbeo::eval::load_eval_objects(manifest, cache, sp, classes, &objs, &err)) {
    std::fprintf(stderr, "hbeo-library: %s\n", err.c_str());
    return 1;
  }
  for (const auto& s : objs.skipped) std::fprintf(stderr, "hbeo-library: skipped %s\n", s.c_str());
  hbeo::eval::OwnedShapeLibrary lib;
  std::vector<std::string> left_out;
  if (!hbeo::eval::build_shape_library(objs.objects, m, &lib, &left_out, &err)) {
    std::fprintf(stderr, "hbeo-library: %s\n", err.c_str());
    return 1;
  }
  for (const auto& s : left_out) std::fprintf(stderr, "hbeo-library: left out %s\n", s.c_str());
  const uint32_t count = uint32_t(lib.lib.count);
  const uint32_t bytes = uint32_t(hbeo::shape_library_bytes(m.grid));
  wf.add_s8("library.bits", {count, bytes}, reinterpret_cast<const int8_t*>(lib.bits.data()));
  wf.add_s8("library.class", {count}, reinterpret_cast<const int8_t*>(lib.classes.data()));
  const std::string base = manifest.substr(manifest.find_last_of('/') + 1);
  wf.set("library", std::to_string(count) + " exemplars: the " + split + " objects of " + base);
  auto check = std::make_unique<cg::LoadedModel>();
  if (!cg::load_model(wf, "m", check.get(), &err)) {
    std::fprintf(stderr, "hbeo-library: the written model would be refused: %s\n", err.c_str());
    return 1;
  }
  if (!cg::write_weights(out, wf, &err)) {
    std::fprintf(stderr, "hbeo-library: %s\n", err.c_str());
    return 1;
  }
  std::printf("hbeo-library: %s: %u exemplars (%s split of %s)\n", out.c_str(), count, split.c_str(),
              base.c_str());
  for (int c = 0; c < m.n_classes; ++c) {
    int n = 0;
    for (uint8_t x : lib.classes) n += x == c ? 1 : 0;
    if (n > 0) std::printf("  %s %d\n", m.class_names[c], n);
  }
  return 0;
}
