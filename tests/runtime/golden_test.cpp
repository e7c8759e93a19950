// Golden: the committed frames through the default model with fixed seeds and
// budgets; one hash of every result bit, compared with
// tests/data/runtime_golden.txt. The same value must come out on every build
// (x86-64 scalar/SSE2/AVX2, aarch64 under qemu, -O0..-O3).
// Regenerate (after the model changes):
//   HBEO_UPDATE_GOLDEN=1 build/<dir>/tests/test_runtime_golden_test
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "hbeo/kernels/isa.h"
#include "runtime_test_util.h"

using namespace rt_test;

namespace {

const char* kGoldenPath = HBEO_TEST_DATA_DIR "/runtime_golden.txt";
const char* kGoldenDefaultPath = HBEO_TEST_DATA_DIR "/runtime_golden_default.txt";

std::string hex64(uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

struct Run {
  const char* label;
  hbeo::Mode mode;
  bool means_first;
  int budget;
  uint64_t seed;
  bool depth_residual = false;
  bool mirror_tta = false;
};

const Run kRuns[] = {
    {"posterior/N25/seed1", hbeo::Mode::kPosterior, false, 25, 1},
    {"posterior/N100/seed7", hbeo::Mode::kPosterior, false, 100, 7},
    {"likelihood/N100/seed1", hbeo::Mode::kLikelihood, false, 100, 1},
    {"posterior-means-first/N10/seed2", hbeo::Mode::kPosterior, true, 10, 2},
    {"uniform/N20/seed3", hbeo::Mode::kUniformSdf, false, 20, 3},
    {"point/seed1", hbeo::Mode::kPointEstimate, false, 1, 1},
    {"posterior-depth-residual/N25/seed4", hbeo::Mode::kPosterior, false, 25, 4, true},
    {"posterior-mirror-tta/N25/seed5", hbeo::Mode::kPosterior, false, 25, 5, false, true},
};

// Compares (or, with HBEO_UPDATE_GOLDEN, writes) one golden file.
void check_golden(const char* path, const char* what, const std::string& lines, uint64_t combined) {
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", model::kModel.weights_crc);
  std::ostringstream file;
  file << "# hbeo runtime golden hash (tests/runtime/golden_test.cpp): result_hash of\n"
       << "# the committed frames through the default model, " << what << ". Regenerate with\n"
       << "#   HBEO_UPDATE_GOLDEN=1 build/<dir>/tests/test_runtime_golden_test\n"
       << lines << "model_crc=" << crc << "\n"
       << "combined=" << hex64(combined) << "\n";

  if (std::getenv("HBEO_UPDATE_GOLDEN") != nullptr) {
    std::ofstream out(path, std::ios::trunc);
    out << file.str();
    REQUIRE(out.good());
    WARN("wrote " << path << ": combined=" << hex64(combined));
    return;
  }
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line, want_crc, want;
  while (std::getline(in, line)) {
    if (line.rfind("model_crc=", 0) == 0) want_crc = line.substr(10);
    if (line.rfind("combined=", 0) == 0) want = line.substr(9);
  }
  INFO("kernels: " << hbeo::kernels::isa_name(hbeo::kernels::isa_active()));
  INFO("this build:\n" << file.str());
  INFO("if the model changed on purpose: HBEO_UPDATE_GOLDEN=1 build/<dir>/tests/test_runtime_golden_test");
  CHECK(want_crc == crc);
  CHECK(want == hex64(combined));
}

}  // namespace

TEST_CASE("golden result hash of the committed frames") {
  Frame frames[4];
  for (int i = 0; i < 4; ++i) REQUIRE(load_frame(kFrameNames[i], &frames[i]));
  Arena a(model::kArenaBytes);
  uint64_t combined = 0xcbf29ce484222325ull;
  std::ostringstream lines;
  for (const Run& run : kRuns) {
    hbeo::Options o = hbeo::Options::paper();
    o.mode = run.mode;
    o.means_first = run.means_first;
    o.depth_residual = run.depth_residual;
    o.mirror_tta = run.mirror_tta;
    hbeo::Estimator est;
    REQUIRE(est.init(a.base, a.size, &model::kModel, o) == hbeo::Status::kOk);
    for (int i = 0; i < 4; ++i) {
      hbeo::Result r;
      hbeo::Budget b;
      b.steps = run.budget;
      REQUIRE(est.estimate(frames[i].view(), b, run.seed, &r) == hbeo::Status::kOk);
      uint64_t h = hbeo::result_hash(r);
      combined = hbeo::result_hash(r, combined);
      lines << "# " << run.label << " " << kFrameNames[i] << " " << hex64(h) << "\n";
    }
  }
  check_golden(kGoldenPath, "the paper's options and single ablations", lines.str(), combined);
}

// The defaults (Options(): mirror, depth residual, these pinhole frames
// rectified, shape retrieval from the model's library, 3 exemplars tried at the
// top 8, 24 refinement moves against the exemplar), N = 100; and the same
// without the library (the completion re-ranking of the top 8 and the moves
// against the MAP's completed shape, the defaults of a model without one).
// The first regenerated when the default model got its shape library (the
// second kept the hashes the defaults had since 2c8cee3, when the
// refinement joined them); both regenerated when the defaults' refinement
// went from 8 to 24 moves (the moves after the first 8 change the MAP).
TEST_CASE("golden result hash of the committed frames, default options") {
  Frame frames[4];
  for (int i = 0; i < 4; ++i) REQUIRE(load_frame(kFrameNames[i], &frames[i]));
  Arena a(model::kArenaBytes);
  uint64_t combined = 0xcbf29ce484222325ull;
  std::ostringstream lines;
  hbeo::Estimator est;
  REQUIRE(est.init(a.base, a.size, &model::kModel) == hbeo::Status::kOk);
  REQUIRE(est.options().completion);
  REQUIRE(est.options().refine_steps == 24);
  REQUIRE(est.options().refine_completed);
  REQUIRE(est.options().retrieval_candidates == 3);
  REQUIRE(est.shape_library() != nullptr);
  for (const bool library : {true, false}) {
    REQUIRE(est.set_shape_library(library ? model::kModel.library : nullptr) == hbeo::Status::kOk);
    for (int i = 0; i < 4; ++i) {
      hbeo::Result r;
      REQUIRE(est.estimate(frames[i].view(), hbeo::Budget{100}, 1, &r) == hbeo::Status::kOk);
      CHECK((r.exemplar >= 0) == library);
      CHECK((r.completion_steps > 0) == !library);
      // result_hash with every top candidate's completion residual folded in
      uint64_t h = hbeo::result_hash(r);
      combined = hbeo::result_hash(r, combined);
      for (int j = 0; j < r.n_top; ++j) {
        uint32_t b;
        std::memcpy(&b, &r.top[j].completion, 4);
        h = (h ^ b) * 0x100000001b3ull;
        combined = (combined ^ b) * 0x100000001b3ull;
      }
      lines << "# " << (library ? "default" : "default_no_library") << "/N100/seed1 " << kFrameNames[i] << " "
            << hex64(h) << "\n";
    }
  }
  check_golden(kGoldenDefaultPath, "default options", lines.str(), combined);
}
