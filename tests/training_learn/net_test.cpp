// MDN NLL (paper eq. 6) against hand-computed values; geodesic error; export
// (BatchNorm folding, NCHW -> NHWC, target scale folded into the head) read
// back into libtorch gives the trained network's outputs.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "hbw.h"
#include "net.h"
#include "weights_file.h"

// libtorch pulls in glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo::learn;

TEST_CASE("MDN NLL matches hand-computed values", "[mdn]") {
  const double ln2pi = std::log(2 * M_PI);
  // K = 1, mean 0, z = 0 -> var = ELU(0) + 1 + 0 = 1, y = (1, 0, 0):
  // 0.5 * 1 + 1.5 ln(2 pi).
  auto p1 = torch::zeros({1, 7});
  auto y = torch::tensor({{1.0f, 0.0f, 0.0f}});
  CHECK(mdn_nll(p1, y, 1, 0.0f).item<double>() == Approx(0.5 + 1.5 * ln2pi).epsilon(1e-6));
  // z = 1 -> var = 2 on every axis, y = (1, 2, -1): 0.5 * 6 / 2 + 1.5 ln(4 pi).
  auto p2 = torch::tensor({{0.0f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f}});
  auto y2 = torch::tensor({{1.0f, 2.0f, -1.0f}});
  CHECK(mdn_nll(p2, y2, 1, 0.0f).item<double>() == Approx(1.5 + 1.5 * std::log(4 * M_PI)).epsilon(1e-6));
  // K = 2, weights softmax(0, ln 3) = (1/4, 3/4), component 0 at y (var 1),
  // component 1 at distance 2 on x, var exp(-1) + eps (z = -1):
  // -ln(1/4 N0 + 3/4 N1) written out.
  const float eps = 1e-4f;
  auto p3 = torch::tensor({{0.0f, float(std::log(3.0)),  // logits
                            0.5f, -0.5f, 0.25f, 2.5f, -0.5f, 0.25f,  // means
                            0.0f, 0.0f, 0.0f, -1.0f, -1.0f, -1.0f}});  // variance pre-acts
  auto y3 = torch::tensor({{0.5f, -0.5f, 0.25f}});
  const double v1 = std::exp(-1.0) + eps, v0 = 1 + eps;
  const double n0 = std::exp(-1.5 * std::log(2 * M_PI * v0));
  const double n1 = std::exp(-0.5 * 4 / v1 - 1.5 * std::log(2 * M_PI * v1));
  CHECK(mdn_nll(p3, y3, 2, eps).item<double>() == Approx(-std::log(0.25 * n0 + 0.75 * n1)).epsilon(1e-5));
  // Translated ELU: continuous at 0 and strictly positive.
  auto z = torch::tensor({-30.0f, -1e-6f, 0.0f, 1e-6f, 2.0f});
  auto v = mdn_variance(z, eps);
  CHECK(v[0].item<float>() > 0);
  CHECK(v[1].item<float>() == Approx(v[3].item<float>()).margin(1e-5));
  CHECK(v[4].item<float>() == Approx(3 + eps));
  // Best mean picks the highest logit.
  auto bm = mdn_best_mean(p3, 2);
  CHECK(bm[0][0].item<float>() == 2.5f);
}

TEST_CASE("geodesic error: known angles and the random-rotation mean", "[so3]") {
  const float a[3] = {0, 0, 0}, b[3] = {0, 0, float(M_PI / 2)}, c[3] = {float(M_PI), 0, 0};
  CHECK(geodesic_deg(a, b) == Approx(90).margin(1e-4));
  CHECK(geodesic_deg(b, b) == Approx(0).margin(1e-3));
  CHECK(geodesic_deg(a, c) == Approx(180).margin(1e-3));
  // |r| > pi is the same rotation as r (1 - 2 pi / |r|).
  const float d[3] = {0, float(1.5 * M_PI), 0}, e[3] = {0, float(-0.5 * M_PI), 0};
  CHECK(geodesic_deg(d, e) == Approx(0).margin(1e-3));
  // Mean geodesic angle of uniform random rotations: pi/2 + 2/pi rad = 126.5 deg.
  std::mt19937_64 rng(1);
  std::normal_distribution<double> nd(0, 1);
  double sum = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    double q[4], s = 0;
    for (double& x : q) s += (x = nd(rng)) * x;
    s = std::sqrt(s);
    const double w = std::abs(q[0]) / s, ang = 2 * std::acos(std::min(1.0, w));
    const double k = std::sqrt(std::max(1e-30, 1 - w * w));
    const double sg = q[0] < 0 ? -1 : 1;
    const float r[3] = {float(sg * q[1] / s / k * ang), float(sg * q[2] / s / k * ang), float(sg * q[3] / s / k * ang)};
    sum += geodesic_deg(a, r);
  }
  CHECK(sum / n == Approx((M_PI / 2 + 2 / M_PI) * 180 / M_PI).margin(1.0));
}

TEST_CASE("export folds BatchNorm and permutes fc inputs; loading back matches", "[export]") {
  torch::manual_seed(3);
  for (int trial = 0; trial < 3; ++trial) {
    NetConfig cfg;
    cfg.input = trial == 0 ? 64 : 32;
    cfg.channels = trial == 0 ? std::vector<int>{16, 32, 64, 128, 64} : std::vector<int>{8, 12, 16, 24, 20};
    cfg.strides = {1, 2, 2, 2, 2};
    cfg.fc = trial == 0 ? 256 : 48;
    cfg.shape_dim = 8 + trial;
    cfg.num_classes = 3;
    cfg.head = trial == 1 ? Head::kRegression : Head::kMdn;
    HbeoNet net(cfg);
    {
      // Non-trivial BatchNorm statistics, as after training.
      torch::NoGradGuard ng;
      for (auto& bn : net->bns) {
        bn->running_mean.uniform_(-0.5, 0.5);
        bn->running_var.uniform_(0.2, 3.0);
        bn->weight.uniform_(0.5, 1.5);
        bn->bias.uniform_(-0.3, 0.3);
      }
    }
    net->eval();
    Subspace sub;
    sub.grid = 4;
    sub.dim = cfg.shape_dim;
    sub.basis = Eigen::MatrixXf::Random(64, sub.dim);
    quantise(&sub);
    ExportInfo info;
    info.classes = {"a", "b", "c"};
    for (int j = 0; j < cfg.shape_dim; ++j) {
      info.target_mean.push_back(0.1f * j - 0.3f);
      info.target_std.push_back(0.5f + 0.2f * j);
    }
    info.provenance = {{"train.seed", "1"}};
    const HbwFile f = export_hbw(net, sub, info);
    const std::string path = "/tmp/hbeo_learn_export_test_" + std::to_string(trial) + ".hbw";
    std::string err;
    // The one reader and writer (codegen/weights_file.h) carries the export.
    REQUIRE(hbeo::codegen::write_weights(path, f, &err));
    HbwFile g;
    REQUIRE(hbeo::codegen::read_weights(path, &g, &err));
    CHECK(g.meta == f.meta);
    HbwModule m;
    REQUIRE(m.load(g, &err));

    // codegen's model parser accepts the file; the bytes on disk are the
    // serialisation of the export, and reading them back gives them again.
    hbeo::codegen::ModelSpec spec;
    INFO(err);
    REQUIRE(hbeo::codegen::parse_model(g, &spec, &err));
    CHECK(spec.head_outputs() == cfg.head_outputs());
    std::vector<uint8_t> disk, b1, b2;
    {
      std::FILE* fp = std::fopen(path.c_str(), "rb");
      REQUIRE(fp);
      int ch;
      while ((ch = std::fgetc(fp)) != EOF) disk.push_back(uint8_t(ch));
      std::fclose(fp);
    }
    REQUIRE(hbeo::codegen::serialize_weights(f, &b1, &err));
    REQUIRE(hbeo::codegen::serialize_weights(g, &b2, &err));
    CHECK(b1 == disk);
    CHECK(b2 == disk);
    // Layout, read by hand: each tensor at the next multiple of 64 after the
    // previous one's end, in export order, data_bytes the last one's end.
    auto u32 = [&](std::size_t at) {
      uint32_t v;
      std::memcpy(&v, &disk[at], 4);
      return v;
    };
    auto u64 = [&](std::size_t at) {
      uint64_t v;
      std::memcpy(&v, &disk[at], 8);
      return v;
    };
    const std::size_t table = 32 + u32(12);
    REQUIRE(u32(16) == f.tensors.size());
    uint64_t end = 0;
    for (std::size_t i = 0; i < f.tensors.size(); ++i) {
      const std::size_t e = table + 128 * i;
      CHECK(std::string(reinterpret_cast<const char*>(&disk[e])) == f.tensors[i].name);
      CHECK(u64(e + 88) == (end + 63) / 64 * 64);
      CHECK(u64(e + 96) == f.tensors[i].data.size());
      end = u64(e + 88) + u64(e + 96);
    }
    CHECK(u64(24) == end);
    std::remove(path.c_str());

    torch::NoGradGuard ng;
    const auto x = torch::rand({5, 1, cfg.input, cfg.input}) * 2 - 1;
    auto ref = net->forward(x);
    for (int j = 0; j < cfg.shape_dim; ++j)
      ref.select(1, j).mul_(info.target_std[j]).add_(info.target_mean[j]);
    const auto got = m.forward(x);
    REQUIRE(got.sizes() == ref.sizes());
    const double rel = ((got - ref).abs().max() / ref.abs().max()).item<double>();
    CHECK(rel < 1e-5);
    // The single-crop entry point gives the same numbers.
    const auto x0 = x[0][0].contiguous();
    const std::vector<float> one = m.forward(x0.data_ptr<float>());
    REQUIRE(int(one.size()) == cfg.head_outputs());
    for (int k = 0; k < cfg.head_outputs(); ++k) CHECK(one[k] == Approx(got[0][k].item<float>()).margin(1e-5));
  }
}
