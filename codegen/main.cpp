// hbeo-codegen: weights file -> NAME_model.h / NAME_model.cpp (docs/runtime.md).
//   hbeo-codegen WEIGHTS --name NAME --out DIR
//   hbeo-codegen --make-random --seed S --out FILE.hbw [--regression]
//   hbeo-codegen WEIGHTS --set-pose-classes LIST --out FILE.hbw
// Exit codes: 0 ok, 1 refused input (message on stderr), 2 usage.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "codegen.h"
#include "weights_file.h"

namespace {

const char* kUsage =
    "usage: hbeo-codegen WEIGHTS.hbw --name NAME --out DIR\n"
    "       hbeo-codegen --make-random --seed S --out FILE.hbw [--regression]\n"
    "       hbeo-codegen WEIGHTS.hbw --set-pose-classes LIST --out FILE.hbw\n"
    "\n"
    "Writes DIR/NAME_model.h and DIR/NAME_model.cpp: alignas(64) const weight\n"
    "arrays, the constexpr hbeo::ModelDesc hbeo::models::NAME_model::kModel and\n"
    "kArenaBytes, the exact arena size of hbeo::Estimator for this model.\n"
    "--make-random writes a deterministic random model of the default network\n"
    "(docs/weights-format.md) for builds before a trained model exists.\n"
    "--set-pose-classes writes a copy of WEIGHTS whose metadata 'pose_classes'\n"
    "is LIST (comma-separated class names, or 'all' to remove the key): the\n"
    "runtime answers an object of any other class with its class and\n"
    "Status::kPoseUnsupported. Tensors are copied unchanged.\n";

int usage(const std::string& why) {
  std::fprintf(stderr, "hbeo-codegen: %s\n%s", why.c_str(), kUsage);
  return 2;
}

bool write_file(const std::string& path, const std::string& text, std::string* err) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    *err = "cannot write '" + path + "'";
    return false;
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) {
    *err = "write failed: '" + path + "'";
    return false;
  }
  return true;
}

std::string base_name(const std::string& p) {
  std::size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

}  // namespace

int main(int argc, char** argv) {
  std::string weights, name, out;
  bool make_random = false, regression = false, have_seed = false, set_pose = false;
  std::string pose_classes;
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto value = [&](std::string* v) {
      if (i + 1 >= argc) return false;
      *v = argv[++i];
      return true;
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--name") {
      if (!value(&name)) return usage("--name needs a value");
    } else if (a == "--out") {
      if (!value(&out)) return usage("--out needs a value");
    } else if (a == "--seed") {
      std::string s;
      if (!value(&s)) return usage("--seed needs a value");
      char* end = nullptr;
      seed = std::strtoull(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0') return usage("--seed must be a non-negative integer");
      have_seed = true;
    } else if (a == "--set-pose-classes") {
      if (!value(&pose_classes)) return usage("--set-pose-classes needs a value");
      set_pose = true;
    } else if (a == "--make-random") {
      make_random = true;
    } else if (a == "--regression") {
      regression = true;
    } else if (!a.empty() && a[0] == '-') {
      return usage("unknown option " + a);
    } else if (weights.empty()) {
      weights = a;
    } else {
      return usage("more than one weights file");
    }
  }
  std::string err;
  if (make_random) {
    if (out.empty()) return usage("--make-random needs --out FILE.hbw");
    if (!weights.empty() || !name.empty() || set_pose)
      return usage("--make-random takes no WEIGHTS, --name or --set-pose-classes");
    hbeo::codegen::RandomModelOptions o;
    o.seed = have_seed ? seed : 1;
    o.mdn = !regression;
    hbeo::codegen::WeightsFile wf = hbeo::codegen::make_random_model(o);
    if (!hbeo::codegen::write_weights(out, wf, &err)) {
      std::fprintf(stderr, "hbeo-codegen: %s\n", err.c_str());
      return 1;
    }
    std::printf("hbeo-codegen: wrote random model %s (seed %llu)\n", out.c_str(), o.seed * 1ull);
    return 0;
  }
  if (weights.empty()) return usage("no weights file given");
  if (set_pose) {
    if (out.empty()) return usage("--set-pose-classes needs --out FILE.hbw");
    if (!name.empty()) return usage("--set-pose-classes takes no --name");
    hbeo::codegen::WeightsFile wf;
    if (!hbeo::codegen::read_weights(weights, &wf, &err)) {
      std::fprintf(stderr, "hbeo-codegen: refused: %s\n", err.c_str());
      return 1;
    }
    if (pose_classes == "all") {
      auto& m = wf.meta;
      m.erase(std::remove_if(m.begin(), m.end(), [](const auto& kv) { return kv.first == "pose_classes"; }),
              m.end());
    } else if (wf.get("pose_classes") != nullptr) {
      wf.set("pose_classes", pose_classes);
    } else {
      // Right after `classes`, where hbeo-train export --pose-classes writes
      // it, so both give the same bytes.
      auto& m = wf.meta;
      auto at = std::find_if(m.begin(), m.end(), [](const auto& kv) { return kv.first == "classes"; });
      m.insert(at == m.end() ? m.end() : at + 1, {"pose_classes", pose_classes});
    }
    hbeo::codegen::ModelSpec spec;
    if (!hbeo::codegen::parse_model(wf, &spec, &err)) {
      std::fprintf(stderr, "hbeo-codegen: refused: %s\n", err.c_str());
      return 1;
    }
    if (!hbeo::codegen::write_weights(out, wf, &err)) {
      std::fprintf(stderr, "hbeo-codegen: %s\n", err.c_str());
      return 1;
    }
    int n_pose = 0;
    for (std::size_t i = 0; i < spec.classes.size(); ++i) n_pose += !(spec.no_pose_classes >> i & 1u);
    std::printf("hbeo-codegen: wrote %s: pose for %d of %zu classes\n", out.c_str(), n_pose,
                spec.classes.size());
    return 0;
  }
  if (name.empty()) return usage("--name is required");
  if (out.empty()) return usage("--out is required");
  hbeo::codegen::WeightsFile wf;
  if (!hbeo::codegen::read_weights(weights, &wf, &err)) {
    std::fprintf(stderr, "hbeo-codegen: refused: %s\n", err.c_str());
    return 1;
  }
  hbeo::codegen::Generated g;
  if (!hbeo::codegen::generate_sources(wf, name, base_name(weights), &g, &err)) {
    std::fprintf(stderr, "hbeo-codegen: refused %s: %s\n", weights.c_str(), err.c_str());
    return 1;
  }
  const std::string stem = out + "/" + name + "_model";
  if (!write_file(stem + ".h", g.header, &err) ||
      !write_file(stem + ".cpp", g.source, &err)) {
    std::fprintf(stderr, "hbeo-codegen: %s\n", err.c_str());
    return 1;
  }
  std::printf("hbeo-codegen: %s -> %s.{h,cpp}, arena %zu bytes\n", weights.c_str(),
              stem.c_str(), g.arena_bytes);
  return 0;
}
