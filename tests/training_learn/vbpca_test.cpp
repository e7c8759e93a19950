// VBPCA recovers a planted low-rank subspace and switches off the extra
// components (ARD); the combined basis (paper eq. 1-2) is orthonormal and
// spans its inputs; int8 quantisation stays within half a step.
#include <random>

#include "subspace.h"
#include "vbpca.h"

// libtorch pulls in glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo::learn;

namespace {

// Largest principal angle (degrees) between span(A) and span(B), both with
// orthonormalised columns.
double max_principal_angle_deg(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::MatrixXd Qa = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ() *
                             Eigen::MatrixXd::Identity(A.rows(), A.cols());
  const Eigen::MatrixXd Qb = Eigen::HouseholderQR<Eigen::MatrixXd>(B).householderQ() *
                             Eigen::MatrixXd::Identity(B.rows(), B.cols());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Qa.transpose() * Qb);
  const double smin = svd.singularValues().minCoeff();
  return std::acos(std::min(1.0, smin)) * 180.0 / M_PI;
}

}  // namespace

TEST_CASE("digamma matches known values", "[vbpca]") {
  CHECK(digamma(1.0) == Approx(-0.5772156649015329).epsilon(1e-12));
  CHECK(digamma(0.5) == Approx(-1.9635100260214235).epsilon(1e-12));
  CHECK(digamma(10.0) == Approx(2.251752589066721).epsilon(1e-12));
  // psi(x + 1) = psi(x) + 1 / x over many x.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(1e-3, 50);
  for (int i = 0; i < 1000; ++i) {
    const double x = u(rng);
    REQUIRE(digamma(x + 1) == Approx(digamma(x) + 1 / x).epsilon(1e-10).margin(1e-9));
  }
}

TEST_CASE("VBPCA recovers a planted subspace, ARD prunes the rest", "[vbpca]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd(0, 1);
  for (int trial = 0; trial < 6; ++trial) {
    const int D = 150 + 37 * trial, N = 120 + 11 * trial, r = 2 + trial % 3, q = r + 4;
    const double noise = 0.05;
    Eigen::MatrixXd Wt(D, r), Xt(r, N), E(D, N);
    for (int i = 0; i < Wt.size(); ++i) Wt.data()[i] = nd(rng);
    for (int i = 0; i < Xt.size(); ++i) Xt.data()[i] = nd(rng);
    for (int i = 0; i < E.size(); ++i) E.data()[i] = noise * nd(rng);
    Eigen::VectorXd mu(D);
    for (int i = 0; i < D; ++i) mu[i] = 3 * nd(rng);
    const Eigen::MatrixXd Y = (Wt * Xt + E).colwise() + mu;

    VbpcaOptions o;
    o.q = q;
    o.max_iters = 5000;
    o.tol = 1e-11;  // ARD pruning is slow; run until it has settled
    const VbpcaResult res = vbpca(Y, o);
    INFO("trial " << trial << " D=" << D << " N=" << N << " r=" << r << " iters " << res.iters);
    CHECK(res.converged);
    // Coordinate ascent never lowers the bound.
    for (size_t i = 1; i < res.bound.size(); ++i)
      REQUIRE(res.bound[i] >= res.bound[i - 1] - 1e-8 * std::abs(res.bound[i - 1]));
    const std::vector<int> act = res.active(1e-4);
    REQUIRE(int(act.size()) == r);
    Eigen::MatrixXd Wa(D, r);
    for (int k = 0; k < r; ++k) Wa.col(k) = res.W.col(act[k]);
    CHECK(max_principal_angle_deg(Wa, Wt) < 1.0);
    // Switched-off columns carry (almost) nothing and have huge precisions.
    for (int j = 0; j < q; ++j)
      if (std::find(act.begin(), act.end(), j) == act.end()) {
        CHECK(res.W.col(j).norm() < 1e-2 * Wa.colwise().norm().minCoeff());
        CHECK(res.alpha[j] > 1e3 * res.alpha[act[0]]);
      }
    // Noise precision and offset recovered.
    CHECK(1 / std::sqrt(res.tau) == Approx(noise).epsilon(0.1));
    // mu is identified only up to the span of W (the latents' sample mean
    // moves along it): compare what lies outside that span.
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(Wt).householderQ() *
                              Eigen::MatrixXd::Identity(D, r);
    const Eigen::VectorXd dmu = res.mu - mu;
    CHECK((dmu - Q * (Q.transpose() * dmu)).norm() / mu.norm() < 0.01);
  }
}

TEST_CASE("combined basis is orthonormal and spans its inputs", "[subspace]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const int D = 200 + 13 * trial, rank = 3 + trial % 7, K = rank + trial % 4;
    Eigen::MatrixXd A(D, rank), C(rank, K);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = nd(rng);
    for (int i = 0; i < C.size(); ++i) C.data()[i] = nd(rng);
    const Eigen::MatrixXd M = A * C;  // K columns of rank `rank`
    const Eigen::MatrixXd B = orthonormal_span(M, 64);
    REQUIRE(B.cols() == rank);
    CHECK((B.transpose() * B - Eigen::MatrixXd::Identity(rank, rank)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((B * (B.transpose() * M) - M).norm() < 1e-10 * M.norm());
    // A cap below the rank keeps the leading directions only.
    const Eigen::MatrixXd B2 = orthonormal_span(M, rank - 1);
    CHECK(B2.cols() == rank - 1);
  }
}

TEST_CASE("build_subspace on a synthetic voxel dataset", "[subspace]") {
  // Two classes of boxes with random extents on an 8^3 grid.
  using hbeo::data::Object;
  hbeo::data::Dataset ds;
  ds.grid = 8;
  ds.classes = {"flat", "tall"};
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> ext(2, 4);
  for (int i = 0; i < 60; ++i) {
    Object o;
    o.class_id = i % 2;
    o.split = i < 40 ? hbeo::data::Split::kTrain : hbeo::data::Split::kTest;
    o.voxels.assign(8 * 8 * 8 / 8, 0);
    const int hx = ext(rng), hz = ext(rng), hy = o.class_id ? 4 : 1 + (ext(rng) > 3);
    for (int z = 4 - hz; z < 4 + hz; ++z)
      for (int y = 0; y < 2 * hy; ++y)
        for (int x = 4 - hx; x < 4 + hx; ++x) {
          const int v = x + 8 * (y + 8 * z);
          o.voxels[v >> 3] |= uint8_t(1 << (v & 7));
        }
    ds.objects.push_back(o);
  }
  SubspaceOptions so;
  so.dim = 16;
  so.verbose = false;
  std::vector<ClassReport> rep;
  const Subspace s = build_subspace(ds, so, &rep);
  REQUIRE(s.dim == 16);
  const Eigen::MatrixXf& B = s.basis;
  CHECK((B.transpose() * B - Eigen::MatrixXf::Identity(16, 16)).cwiseAbs().maxCoeff() < 1e-5f);
  // Every training object lies close to the span (they are what it was fit on).
  for (const auto& o : ds.objects) {
    if (o.split != hbeo::data::Split::kTrain) continue;
    const Eigen::VectorXf v = voxel_vector(o, 8);
    CHECK((B * (B.transpose() * v) - v).norm() < 0.35f * v.norm());
  }
  REQUIRE(rep.size() == 2);
  for (const auto& r : rep) {
    CHECK(r.heldout_objects == 10);
    REQUIRE(r.dims == std::vector<int>{16});
    CHECK(r.iou_f32[0] > 0.8);
    CHECK(r.iou_s8[0] > 0.75);
  }
  // Quantisation error within half a step per element.
  const Eigen::MatrixXf Bq = s.dequantised();
  for (int j = 0; j < s.dim; ++j)
    CHECK((Bq.col(j) - B.col(j)).cwiseAbs().maxCoeff() <= 0.5f * s.q_scale[j] * 1.0001f);
}
