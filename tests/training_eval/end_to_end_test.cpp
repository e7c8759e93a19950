// A tiny whole evaluation: one procedural car, the random models, both
// tracks; the JSON must be well formed, complete and the same for a seed.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "../../firmware_demo/frame.h"
#include "codegen.h"
#include "hbeo/kernels/so3.h"
#include "procedural.h"
#include "run.h"
#include "weights_file.h"

using namespace hbeo;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string read_text(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Models {
  codegen::LoadedModel mdn, reg;
  Models() {
    codegen::RandomModelOptions o;
    std::string err;
    o.seed = 5;
    REQUIRE(codegen::load_model(codegen::make_random_model(o), "mdn", &mdn, &err));
    o.mdn = false;
    o.seed = 6;
    REQUIRE(codegen::load_model(codegen::make_random_model(o), "reg", &reg, &err));
  }
};

eval::EvalObject procedural_car(uint64_t seed = 11, const char* name = "procedural-car") {
  eval::EvalObject obj;
  obj.name = name;
  obj.cls = "car";
  data::SplitMix rng{seed};
  std::string err;
  REQUIRE(data::generate_shape("car", &rng, &obj.mesh, &err));
  double ext[3];
  REQUIRE(data::normalize_canonical(&obj.mesh, ext, &err));
  obj.metric_scale = 1.2;  // a toy car, well inside the sensor's range
  return obj;
}

json run_once(const Models& m, const std::vector<eval::EvalObject>& objs, const std::string& dir,
              const std::string& md, int threads = 1) {
  eval::RunConfig cfg;
  cfg.options.views_per_object = 3;
  cfg.options.steps = 12;
  cfg.options.seed = 9;
  cfg.options.progress = false;
  cfg.mdn = &m.mdn.desc;
  cfg.regression = &m.reg.desc;
  cfg.out_dir = dir;
  cfg.results_md = md;
  cfg.plots = false;
  cfg.info.command = "test";
  cfg.threads = threads;
  std::string err;
  INFO(err);
  REQUIRE(eval::run_evaluation(cfg, objs, &err));
  std::ifstream f(dir + "/eval.json");
  REQUIRE(f);
  return json::parse(f);  // throws (fails the test) on malformed JSON
}

}  // namespace

TEST_CASE("end to end: one procedural object, random models, both tracks", "[e2e]") {
  const Models m;
  const eval::EvalObject obj = procedural_car();
  const std::string root = (fs::temp_directory_path() / "hbeo_eval_e2e_test").string();
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string md = root + "/RESULTS.md";
  {
    std::ofstream f(md);
    f << "# Results\n\nbefore\n\n<!-- eval:begin -->\nold section\n<!-- eval:end -->\n\nafter: benchmarks\n";
  }
  const json a = run_once(m, {obj}, root + "/a", md);

  REQUIRE(a["format"] == "hbeo-eval-v1");
  {
    // The summary beside RESULTS.md: every row per track and class, the
    // default options' row marked, the same numbers as eval.json's aggregates.
    std::ifstream sf(root + "/results/summary.json");
    REQUIRE(sf);
    const json s = json::parse(sf);
    REQUIRE(s["format"] == "hbeo-eval-summary-v1");
    int defaults = 0, matched = 0;
    for (const auto& row : s["rows"]) {
      if (row["default"].get<bool>()) {
        ++defaults;
        CHECK(row["method"].get<std::string>().find("(default)") != std::string::npos);
      }
      for (const auto& ag : a["aggregates"])
        if (ag["track"] == row["track"])
          for (const auto& r : ag["rows"])
            if (r["key"] == row["key"] && r["n"] == row["n"] &&
                r["classes"].contains(row["class"].get<std::string>())) {
              CHECK(r["classes"][row["class"].get<std::string>()]["mean_deg"].get<double>() ==
                    row["mean_deg"].get<double>());
              ++matched;
            }
    }
    CHECK(defaults >= 2);  // both tracks, class all at least
    CHECK(matched == int(s["rows"].size()));
  }
  const auto& recs = a["records"];
  REQUIRE(recs.size() == 6);  // 3 views x 2 tracks
  int ok = 0;
  for (const auto& r : recs) {
    CHECK(r["class"] == "car");
    CHECK((r["track"] == "ortho" || r["track"] == "sensor"));
    if (!r["ok"].get<bool>()) continue;
    ++ok;
    const auto& e = r["error_deg"];
    for (const char* k : {"hbeo_regression", "mdn_top_mean", "mdn_mirror_point"}) {
      REQUIRE(e.contains(k));
      CHECK(e[k].get<double>() >= 0.0);
      CHECK(e[k].get<double>() <= 180.0);
    }
    for (const char* k : {"posterior_map", "posterior_mle", "likelihood", "means_first",
                          "depth_residual", "mdn_oracle", "uniform_sdf", "uniform_oracle",
                          "known_shape", "sdf_weight", "mirror_tta", "mirror_depth",
                          "known_mirror_depth"}) {
      REQUIRE(e.contains(k));
      // N = 1, 5, 10 recorded (N <= steps); oracles never get worse with N.
      CHECK(e[k].size() == 3);
      CHECK(e[k]["1"].get<double>() <= 180.0);
    }
    CHECK(e["mdn_oracle"]["10"].get<double>() <= e["mdn_oracle"]["1"].get<double>());
    CHECK(e["uniform_oracle"]["10"].get<double>() <= e["uniform_oracle"]["5"].get<double>());
    // The oracle is the closest sample: never worse than the MAP it chose from.
    CHECK(e["mdn_oracle"]["10"].get<double>() <= e["posterior_map"]["10"].get<double>() + 1e-3);
    // Likelihood mode and the posterior run's MLE take the same draws.
    CHECK(r["mle_mismatch_steps"] == 0);
    CHECK(e["likelihood"]["10"].get<double>() == Approx(e["posterior_mle"]["10"].get<double>()));
    CHECK(r["time_s"]["posterior_map"]["10"].get<double>() > 0.0);
    CHECK(r["pred"].contains("posterior"));
    CHECK(r["pred"].contains("known_shape"));
    CHECK(r["pred"].contains("mirror_tta"));
    // The perspective verifier and the rectified crop's rows run on the
    // pinhole (sensor) track only.
    CHECK(e.contains("perspective") == (r["track"] == "sensor"));
    CHECK(e.contains("rectify") == (r["track"] == "sensor"));
    CHECK(e.contains("rectify_oracle") == (r["track"] == "sensor"));
  }
  CHECK(ok == 6);

  const auto& aggs = a["aggregates"];
  REQUIRE(aggs.size() == 2);
  for (const auto& t : aggs) {
    REQUIRE(t["rows"].size() > 5);
    for (const auto& row : t["rows"]) {
      REQUIRE(row["classes"].contains("car"));
      REQUIRE(row["classes"].contains("all"));
      CHECK(row["classes"]["car"]["n"] == 3);
    }
    CHECK(t["curves"]["car"]["posterior_map"]["mean"].size() == 12);
    // One object: its per-object figures are the class's Posterior row at N = steps.
    REQUIRE(t["objects"].size() == 1);
    const auto& o = t["objects"][0];
    CHECK(o["object"] == "procedural-car");
    CHECK(o["views"] == 3);
    for (const auto& row : t["rows"])
      if (row["key"] == "posterior_map" && row["n"] == 12) {
        CHECK(o["posterior_mean_deg"].get<double>() == Approx(row["classes"]["car"]["mean_deg"].get<double>()));
        CHECK(o["posterior_gross_rate"].get<double>() == Approx(row["classes"]["car"]["gross_rate"].get<double>()));
      }
    CHECK(o["posterior_over_90_rate"].get<double>() <= o["posterior_gross_rate"].get<double>());
    CHECK(o["mdn_oracle_mean_deg"].get<double>() <= o["posterior_mean_deg"].get<double>() + 1e-3);
    CHECK(o["known_shape_mean_deg"].get<double>() >= 0.0);
  }

  // The RESULTS.md section replaced, the rest kept.
  const std::string text = read_text(md);
  CHECK(text.find("before\n") != std::string::npos);
  CHECK(text.find("after: benchmarks\n") != std::string::npos);
  CHECK(text.find("old section") == std::string::npos);
  CHECK(text.find("Mean angular error") != std::string::npos);
  CHECK(text.find("**Hardest objects**") != std::string::npos);
  CHECK(text.find("| car | procedural-car | 3 |") != std::string::npos);
  CHECK(text.find("<!-- eval:begin -->") < text.find("<!-- eval:end -->"));

  // Same seed, same records (times aside).
  json b = run_once(m, {obj}, root + "/b", "");
  json ra = a["records"], rb = b["records"];
  for (auto* r : {&ra, &rb})
    for (auto& x : *r) x.erase("time_s");
  CHECK(ra == rb);
  fs::remove_all(root);
}

TEST_CASE("end to end: the records do not depend on the number of threads", "[e2e]") {
  const Models m;
  const std::vector<eval::EvalObject> objs = {procedural_car(11, "car-a"), procedural_car(12, "car-b"),
                                              procedural_car(13, "car-c")};
  const std::string root = (fs::temp_directory_path() / "hbeo_eval_threads_test").string();
  fs::remove_all(root);
  fs::create_directories(root);
  json a = run_once(m, objs, root + "/a", root + "/a.md", 1);
  json b = run_once(m, objs, root + "/b", root + "/b.md", 3);
  REQUIRE(a["records"].size() == 18);  // 3 objects x 3 views x 2 tracks, in object order
  CHECK(a["records"][0]["object"] == "car-a");
  CHECK(a["records"][17]["object"] == "car-c");
  for (auto* j : {&a, &b})
    for (auto& x : (*j)["records"]) x.erase("time_s");
  CHECK(a["records"] == b["records"]);
  // Per-class rows and per-object tables, runtimes aside.
  for (auto* j : {&a, &b})
    for (auto& t : (*j)["aggregates"])
      for (auto& row : t["rows"]) row.erase("runtime_median_s");
  CHECK(a["aggregates"] == b["aggregates"]);
  // Figure 2 shows the same view.
  auto caption = [&](const std::string& p) {
    const std::string t = read_text(p);
    const size_t i = t.find("Like the paper's figure 2");
    return i == std::string::npos ? std::string() : t.substr(i, t.find('\n', i) - i);
  };
  CHECK_FALSE(caption(root + "/a.md").empty());
  CHECK(caption(root + "/a.md") == caption(root + "/b.md"));
  fs::remove_all(root);
}

TEST_CASE("merge_results appends to a file without markers and creates a missing one", "[e2e]") {
  const std::string root = (fs::temp_directory_path() / "hbeo_eval_merge_test").string();
  fs::remove_all(root);
  fs::create_directories(root);
  std::string err;
  const std::string p = root + "/R.md";
  {
    std::ofstream f(p);
    f << "# Benchmarks\n\nkeep me";
  }
  REQUIRE(eval::merge_results(p, "one\n", &err));
  REQUIRE(eval::merge_results(p, "two\n", &err));
  const std::string t = read_text(p);
  CHECK(t.find("keep me\n") != std::string::npos);
  CHECK(t.find("one") == std::string::npos);
  CHECK(t.find("<!-- eval:begin -->\ntwo\n<!-- eval:end -->") != std::string::npos);
  REQUIRE(eval::merge_results(root + "/new.md", "x\n", &err));
  CHECK(read_text(root + "/new.md").find("<!-- eval:begin -->\nx\n") != std::string::npos);
  fs::remove_all(root);
}

// An accuracy bound, not a range check: the committed default model on the
// committed demo frames, the demo's configuration (posterior, N = 100, seed
// 1). Measured errors (firmware_demo/frames/README.md): airplane 20.79,
// car 1.88, chair 6.54, sofa 13.76 deg, mean 10.74. Bounds: 30 deg per frame
// (9.2 deg above the worst) and 15 deg mean (4.3 deg above), the figures the
// README documents beside the frames. The runtime's bits are the same on
// every build, so only a change to the model, the runtime or the frames moves
// them.
TEST_CASE("end to end: the committed model on the demo frames stays within the documented bound", "[e2e]") {
  constexpr double kFrameBoundDeg = 30.0, kMeanBoundDeg = 15.0;
  codegen::WeightsFile wf;
  codegen::LoadedModel lm;
  std::string err;
  REQUIRE(codegen::read_weights(std::string(HBEO_SOURCE_DIR) + "/models/default.hbw", &wf, &err));
  REQUIRE(codegen::load_model(wf, "default", &lm, &err));
  const std::size_t bytes = hbeo::arena_bytes(lm.desc);
  REQUIRE(bytes > 0);
  std::vector<uint8_t> raw(bytes + 64);
  uint8_t* arena = raw.data() + (64 - reinterpret_cast<std::uintptr_t>(raw.data()) % 64) % 64;
  hbeo::Estimator est;
  REQUIRE(est.init(arena, bytes, &lm.desc) == hbeo::Status::kOk);
  const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
  std::vector<uint16_t> depth(cap);
  std::vector<uint8_t> mask(cap);
  double sum = 0;
  int n = 0;
  for (const char* name : {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25", "sofa_az300_el15"}) {
    const std::string path = std::string(HBEO_SOURCE_DIR) + "/firmware_demo/frames/" + name + ".hbf";
    hbeo::demo::FrameHeader fh;
    REQUIRE(hbeo::demo::read_frame(path.c_str(), &fh, depth.data(), mask.data(), cap));
    hbeo::Result r;
    REQUIRE(est.estimate(hbeo::demo::frame_view(fh, depth.data(), mask.data()), hbeo::Budget{100}, 1, &r) ==
            hbeo::Status::kOk);
    REQUIRE(r.status == hbeo::Status::kOk);
    const double e = hbeo::kernels::so3_geodesic_deg(fh.R_gt, r.map.R);
    INFO(name << ": error " << e << " deg");
    CHECK(e <= kFrameBoundDeg);
    sum += e;
    ++n;
  }
  INFO("mean error " << sum / n << " deg");
  CHECK(sum / n <= kMeanBoundDeg);
}
