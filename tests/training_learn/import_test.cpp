// import_hbw: an exported .hbw back into a run directory. The imported
// network in eval mode is the file's (to float rounding), exporting it again
// gives the file's tensors back, fit --init-from accepts it and starts where
// the file's network stands, and files that do not fit the dataset are
// refused with a message.
#include <cmath>
#include <filesystem>

#include "fit.h"
#include "fit_fixture.h"
#include "import.h"

// libtorch pulls in glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo;
using namespace hbeo::learn;
using namespace hbeo::learn::fit_fixture;

namespace {

// Largest |a - b| over two f32 tensors of the same name and shape.
double max_diff(const codegen::Tensor& a, const codegen::Tensor& b) {
  REQUIRE(a.numel() == b.numel());
  double m = 0;
  for (size_t i = 0; i < a.numel(); ++i) m = std::max(m, double(std::fabs(a.f32()[i] - b.f32()[i])));
  return m;
}

double max_abs(const codegen::Tensor& a) {
  double m = 0;
  for (size_t i = 0; i < a.numel(); ++i) m = std::max(m, double(std::fabs(a.f32()[i])));
  return m;
}

struct Trained {
  data::Dataset ds = make_dataset(4, 1, 40, 10);
  Subspace sub = make_subspace(ds);
  std::string run = tmpdir("import_base");
  HbwFile file;
  FitResult result;
  Trained() {
    FitOptions o = small_options();
    o.views_per_epoch = 96;
    o.epochs = 2;
    std::string err;
    REQUIRE(fit(ds, sub, o, run, &result, &err));
    REQUIRE(export_run(run, sub, run + "/model.hbw", &err, 0.4f));
    REQUIRE(codegen::read_weights(run + "/model.hbw", &file, &err));
  }
  ~Trained() { std::filesystem::remove_all(run); }
};

}  // namespace

TEST_CASE("import: the file's network back, and export gives the file again", "[import]") {
  Trained t;
  const std::string dir = tmpdir("import_run");
  ImportOptions io;
  io.calib_views = 64;
  io.command = "test";
  ImportReport rep;
  std::string err;
  REQUIRE(import_hbw(t.file, t.ds, io, dir, &rep, &err));
  CHECK(rep.calib_views == 64);
  INFO("eval diff " << rep.max_abs_diff_eval << ", train diff " << rep.max_abs_diff_train << ", outputs up to "
                    << rep.max_abs_output);
  REQUIRE(rep.max_abs_output > 0);
  CHECK(rep.max_abs_diff_eval < 1e-4 * std::max(1.0, rep.max_abs_output));
  // Training mode normalises by the batch's own statistics: close, not equal.
  CHECK(rep.max_abs_diff_train < 0.5 * std::max(1.0, rep.max_abs_output));

  // The subspace is the file's own.
  Subspace sub;
  REQUIRE(load_subspace(dir + "/subspace.hbs", &sub, &err));
  CHECK(sub.q_basis == t.sub.q_basis);
  CHECK(sub.q_scale == t.sub.q_scale);

  // Export again: every tensor of the file within float rounding.
  REQUIRE(export_run(dir, sub, dir + "/again.hbw", &err, 0.4f));
  HbwFile again;
  REQUIRE(codegen::read_weights(dir + "/again.hbw", &again, &err));
  REQUIRE(again.tensors.size() == t.file.tensors.size());
  for (const auto& a : t.file.tensors) {
    const codegen::Tensor* b = again.find(a.name);
    REQUIRE(b);
    if (a.dtype != codegen::DType::kF32) {
      CHECK(std::equal(a.data.begin(), a.data.end(), b->data.begin()));
      continue;
    }
    INFO(a.name);
    CHECK(max_diff(a, *b) <= 1e-5 * std::max(1.0, max_abs(a)));
  }
  for (const char* k : {"head", "classes", "input", "grid", "shape_dim", "shape_threshold", "layers", "layer.0"}) {
    REQUIRE(again.get(k));
    CHECK(*again.get(k) == *t.file.get(k));
  }

  // A warm start from it trains, and begins where the file's network stands:
  // a zero-loss epoch keeps its validation error near the base run's.
  FitOptions z = small_options();
  z.views_per_epoch = 96;
  z.epochs = 1;
  z.lambda_p = z.lambda_s = z.lambda_c = 0;
  z.init_from = dir;
  const std::string warm = tmpdir("import_warm");
  FitResult rw;
  REQUIRE(fit(t.ds, sub, z, warm, &rw, &err));
  CHECK(std::abs(rw.history.back().val_mean_deg - t.result.history.back().val_mean_deg) < 20.0);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(warm);
}

TEST_CASE("import: refuses a file that does not fit the dataset", "[import]") {
  Trained t;
  const std::string dir = tmpdir("import_bad");
  std::string err;
  ImportOptions io;
  io.calib_views = 16;
  {
    data::Dataset other = t.ds;
    other.classes = {"car", "sofa"};
    CHECK_FALSE(import_hbw(t.file, other, io, dir, nullptr, &err));
    CHECK(err.find("classes") != std::string::npos);
  }
  {
    data::Dataset other = t.ds;
    other.adapter_margin += 0.05f;
    CHECK_FALSE(import_hbw(t.file, other, io, dir, nullptr, &err));
    CHECK(err.find("margin") != std::string::npos);
  }
  {
    HbwFile f = t.file;
    for (auto& kv : f.meta)
      if (kv.first == "layer.1") kv.second = "conv k=5 s=2 p=2 cin=8 cout=16 act=relu";
    CHECK_FALSE(import_hbw(f, t.ds, io, dir, nullptr, &err));
    CHECK(err.find("layer 1") != std::string::npos);
  }
  {
    HbwFile f = t.file;
    for (auto& kv : f.meta)
      if (kv.first == "grid") kv.second = "8";
    CHECK_FALSE(import_hbw(f, t.ds, io, dir, nullptr, &err));
    CHECK(err.find("subspace") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}
