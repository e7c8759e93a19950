// Shape completion (complete.h): the solve against a double-precision
// reference of the same coarse objective (Eigen) on random small problems,
// and the labels and residual at the true pose of a rendered grid.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <eigen3/Eigen/Dense>

#include "hbeo/kernels/complete.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"

using namespace hbeo::kernels;
using hbeo::Status;

namespace {
// The Gram's double sums, as the runtime gives them from its arena.
void* gram_scratch() {
  static std::vector<double> s(complete_gram_scratch_bytes() / sizeof(double));
  return s.data();
}
}  // namespace

namespace {

struct Problem {
  int g, d;
  std::vector<int8_t> basis;
  std::vector<float> scale, mean, prior;
  std::vector<uint8_t> n_occ, n_free;
  CompleteModel model() const { return CompleteModel{g, d, basis.data(), scale.data(), mean.data()}; }
};

Problem random_problem(std::mt19937& rng, int g, int d) {
  Problem p;
  p.g = g;
  p.d = d;
  const int n = g * g * g, nb = n / 8;
  std::uniform_int_distribution<int> b8(-127, 127);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  p.basis.resize(size_t(d) * n);
  for (auto& b : p.basis) b = int8_t(b8(rng));
  p.scale.resize(d);
  for (auto& s : p.scale) s = 0.002f + 0.01f * u01(rng);
  p.mean.resize(n);
  for (auto& m : p.mean) m = u01(rng) < 0.7f ? 0.02f * u01(rng) : u01(rng);
  p.prior.resize(d);
  for (auto& o : p.prior) o = 2.0f * u01(rng) - 1.0f;
  p.n_occ.resize(nb);
  p.n_free.resize(nb);
  for (int b = 0; b < nb; ++b) {
    const float r = u01(rng);
    int no = 0, nf = 8;
    if (r < 0.2f) {  // unknown and surface blocks
      no = int(u01(rng) * 4.0f);
      nf = int(u01(rng) * float(9 - no));
    } else if (r < 0.3f) {
      no = 0;
      nf = 0;
    }
    p.n_occ[b] = uint8_t(no);
    p.n_free[b] = uint8_t(nf);
  }
  return p;
}

// The coarse objective in double: sum_b no (p_b - 1)^2 + nf p_b^2 + lambda |o - prior|^2.
void reference(const Problem& p, double lambda, Eigen::VectorXd* o, double* res_occ,
               double* res_free) {
  const int g = p.g, gc = g / 2, d = p.d, n = g * g * g;
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(d, d) * lambda;
  Eigen::VectorXd rhs(d);
  for (int j = 0; j < d; ++j) rhs[j] = lambda * p.prior[j];
  std::vector<Eigen::VectorXd> rows(size_t(gc) * gc * gc);
  std::vector<double> mu(rows.size());
  long tot_o = 0, tot_f = 0;
  for (int bz = 0; bz < gc; ++bz)
    for (int by = 0; by < gc; ++by)
      for (int bx = 0; bx < gc; ++bx) {
        const int b = (bz * gc + by) * gc + bx;
        Eigen::VectorXd w = Eigen::VectorXd::Zero(d);
        double m = 0;
        for (int k = 0; k < 2; ++k)
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
              const int v = ((2 * bz + k) * g + 2 * by + j) * g + 2 * bx + i;
              for (int q = 0; q < d; ++q) w[q] += double(p.basis[size_t(q) * n + v]) * p.scale[q] / 8.0;
              m += p.mean[v] / 8.0;
            }
        rows[b] = w;
        mu[b] = m;
        const double no = p.n_occ[b], nk = no + p.n_free[b];
        tot_o += p.n_occ[b];
        tot_f += p.n_free[b];
        A += nk * w * w.transpose();
        rhs += (no - nk * m) * w;
      }
  *o = A.ldlt().solve(rhs);
  double so = 0, sf = 0;
  for (size_t b = 0; b < rows.size(); ++b) {
    const double pb = mu[b] + rows[b].dot(*o);
    so += p.n_occ[b] * (pb - 1) * (pb - 1);
    sf += p.n_free[b] * pb * pb;
  }
  *res_occ = tot_o ? so / double(tot_o) : 0;
  *res_free = tot_f ? sf / double(tot_f) : 0;
}

CompleteLabels labels_of(Problem& p) {
  CompleteLabels l;
  l.n_occ = p.n_occ.data();
  l.n_free = p.n_free.data();
  for (size_t b = 0; b < p.n_occ.size(); ++b) {
    l.occupied += p.n_occ[b];
    l.free += p.n_free[b];
    l.unknown += 8 - p.n_occ[b] - p.n_free[b];
  }
  return l;
}

}  // namespace

TEST_CASE("complete_solve matches a double-precision solve of the same objective") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    const int g = trial % 3 == 0 ? 8 : (trial % 3 == 1 ? 12 : 16);
    const int d = trial % 4 == 0 ? 1 : (trial % 4 == 1 ? 7 : (trial % 4 == 2 ? 32 : 64));
    Problem p = random_problem(rng, g, d);
    const float lambda = trial % 2 ? 0.3f : 3.0f;
    CompleteGram gram;
    REQUIRE(complete_gram(p.model(), &gram, gram_scratch()) == Status::kOk);
    CompleteLabels lab = labels_of(p);
    std::vector<float> scratch(complete_solve_scratch_floats(d));
    std::vector<float> coeff(d);
    CompleteFit fit;
    REQUIRE(complete_solve(p.model(), gram, lab, p.prior.data(), lambda, scratch.data(),
                           scratch.size(), coeff.data(), &fit) == Status::kOk);
    Eigen::VectorXd o;
    double ro = 0, rf = 0;
    reference(p, lambda, &o, &ro, &rf);
    INFO("g " << g << " d " << d << " lambda " << lambda);
    double err = 0, mag = 0;
    for (int j = 0; j < d; ++j) {
      err = std::max(err, std::fabs(double(coeff[j]) - o[j]));
      mag = std::max(mag, std::fabs(o[j]));
    }
    CHECK(err <= 2e-3 * (1.0 + mag));
    CHECK(std::fabs(fit.res_occ - ro) <= 2e-3 * (1.0 + ro));
    CHECK(std::fabs(fit.res_free - rf) <= 2e-3 * (1.0 + rf));
    CHECK(fit.residual == Approx(0.5 * (ro + rf)).epsilon(3e-3).margin(1e-4));
    // Same bits on a second call (no state).
    std::vector<float> coeff2(d);
    CompleteFit fit2;
    REQUIRE(complete_solve(p.model(), gram, lab, p.prior.data(), lambda, scratch.data(),
                           scratch.size(), coeff2.data(), &fit2) == Status::kOk);
    CHECK(coeff2 == coeff);
    CHECK(fit2.residual == fit.residual);
  }
}

TEST_CASE("complete_solve refuses bad arguments") {
  std::mt19937 rng(3);
  Problem p = random_problem(rng, 8, 4);
  CompleteGram gram;
  REQUIRE(complete_gram(p.model(), &gram, gram_scratch()) == Status::kOk);
  CompleteLabels lab = labels_of(p);
  std::vector<float> scratch(complete_solve_scratch_floats(4));
  CompleteFit fit;
  CHECK(complete_solve(p.model(), gram, lab, p.prior.data(), 0.0f, scratch.data(), scratch.size(),
                       nullptr, &fit) == Status::kInvalidArgument);
  CHECK(complete_solve(p.model(), gram, lab, p.prior.data(), 1.0f, scratch.data(),
                       scratch.size() - 1, nullptr, &fit) == Status::kInvalidArgument);
  CompleteModel odd = p.model();
  odd.g = 7;
  CHECK(complete_gram(odd, &gram, gram_scratch()) == Status::kInvalidArgument);
  CompleteModel big = p.model();
  big.d = kCompleteMaxDim + 1;
  CHECK(complete_gram(big, &gram, gram_scratch()) == Status::kInvalidArgument);
}

namespace {

// An asymmetric solid (an L of boxes) in a 32^3 grid.
std::vector<uint8_t> l_shape(int g) {
  std::vector<uint8_t> occ(size_t(g) * g * g, 0);
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) {
        const bool base = x >= 4 && x < 28 && y >= 20 && y < 28 && z >= 8 && z < 24;
        const bool post = x >= 4 && x < 12 && y >= 4 && y < 20 && z >= 8 && z < 18;
        occ[(size_t(z) * g + y) * g + x] = base || post;
      }
  return occ;
}

struct Labelled {
  double occ_precision = 0, free_precision = 0;
  CompleteFit fit;
  int occupied = 0;
};

// Renders the grid at R_true as the "input", then labels and solves at R.
Labelled label_at(const std::vector<uint8_t>& occ, int g, const float R_true[9], const float R[9]) {
  const int S = 64;
  VoxelGrid grid;
  REQUIRE(voxel_grid_build_u8(occ.data(), g, &grid) == Status::kOk);
  std::vector<float> depth(S * S), in(S * S), cdepth(S * S), scratch(S * S);
  std::vector<uint8_t> mask(S * S), sil(S * S), cls(S * S);
  OrthoFit f_in{}, f{};
  REQUIRE(raycast_ortho_fitted(grid, R_true, S, 0.1f, depth.data(), mask.data(), &f_in) == Status::kOk);
  float zmin = 1e9f;
  for (int p = 0; p < S * S; ++p)
    if (mask[p]) zmin = std::min(zmin, depth[p]);
  for (int p = 0; p < S * S; ++p) in[p] = mask[p] ? (depth[p] - zmin) / f_in.side : -1.0f;
  REQUIRE(raycast_ortho_fitted(grid, R, S, 0.1f, cdepth.data(), sil.data(), &f) == Status::kOk);
  CompleteAlign a;
  REQUIRE(complete_align(in.data(), mask.data(), sil.data(), cdepth.data(), S, f, scratch.data(), &a) ==
          Status::kOk);
  complete_pixel_classes(mask.data(), S, cls.data());
  const int gc = g / 2, nb = gc * gc * gc;
  std::vector<uint8_t> no(nb), nf(nb);
  CompleteLabels lab;
  lab.n_occ = no.data();
  lab.n_free = nf.data();
  REQUIRE(complete_label(in.data(), cls.data(), S, g, R, a, &lab) == Status::kOk);
  // Block-level precision: occupied labels in blocks whose fine voxels are
  // mostly occupied, free labels in blocks with no occupied voxel.
  Labelled out;
  double occ_hit = 0, free_hit = 0;
  for (int b = 0; b < nb; ++b) {
    const int bx = b % gc, by = (b / gc) % gc, bz = b / (gc * gc);
    int truth = 0;
    for (int k = 0; k < 8; ++k)
      truth += occ[(size_t(2 * bz + (k >> 2)) * g + 2 * by + ((k >> 1) & 1)) * g + 2 * bx + (k & 1)];
    occ_hit += no[b] * (truth > 0);
    free_hit += nf[b] * (truth == 0);
  }
  out.occ_precision = lab.occupied ? occ_hit / lab.occupied : 0;
  out.free_precision = lab.free ? free_hit / lab.free : 0;
  out.occupied = lab.occupied;
  // A one-vector model whose mean is the true shape: the true pose fits.
  std::vector<int8_t> basis(size_t(g) * g * g);
  std::mt19937 rng(5);
  for (auto& v : basis) v = int8_t(int(rng() % 255) - 127);
  std::vector<float> mean(occ.begin(), occ.end());
  const float scale = 1e-3f, prior = 0.0f;
  CompleteModel m{g, 1, basis.data(), &scale, mean.data()};
  CompleteGram gram;
  REQUIRE(complete_gram(m, &gram, gram_scratch()) == Status::kOk);
  std::vector<float> ws(complete_solve_scratch_floats(1));
  REQUIRE(complete_solve(m, gram, lab, &prior, 0.3f, ws.data(), ws.size(), nullptr, &out.fit) ==
          Status::kOk);
  return out;
}

}  // namespace

TEST_CASE("labels at the true pose of a rendered grid, and the residual tells it from a flip") {
  const int g = 32;
  const auto occ = l_shape(g);
  const float r_true[3] = {0.4f, -0.7f, 0.2f};
  float Rt[9];
  so3_exp(r_true, Rt);
  const Labelled t = label_at(occ, g, Rt, Rt);
  INFO("occupied " << t.occupied << " precision occ " << t.occ_precision << " free "
                   << t.free_precision << " residual " << t.fit.residual);
  CHECK(t.occupied > 100);
  CHECK(t.occ_precision > 0.9);
  CHECK(t.free_precision > 0.99);
  // 180 degrees about the camera's up axis, applied in the camera frame.
  const float flip_r[3] = {0.0f, 3.14159265f, 0.0f};
  float F[9], Rf[9];
  so3_exp(flip_r, F);
  so3_mul(F, Rt, Rf);
  const Labelled f = label_at(occ, g, Rt, Rf);
  INFO("flip residual " << f.fit.residual);
  CHECK(t.fit.residual < 0.5f * f.fit.residual);
}

TEST_CASE("complete_solve_next reuses the sums across candidates") {
  std::mt19937 rng(11);
  const int g = 16, d = 64, nb = (g / 2) * (g / 2) * (g / 2);
  Problem base = random_problem(rng, g, d);
  CompleteGram gram;
  REQUIRE(complete_gram(base.model(), &gram, gram_scratch()) == Status::kOk);
  std::vector<float> sums(complete_state_floats(d)), work(complete_work_floats(d));
  std::vector<uint8_t> so(nb), sf(nb);
  CompleteState st{sums.data(), so.data(), sf.data(), false};
  std::vector<float> scratch(complete_solve_scratch_floats(d));
  for (int c = 0; c < 6; ++c) {
    // Labels of the next candidate: a fresh random set, or the last one
    // with a few blocks changed.
    Problem p = base;
    if (c % 2 == 1) {
      Problem q = random_problem(rng, g, d);
      p.n_occ = q.n_occ;
      p.n_free = q.n_free;
    } else if (c > 0) {
      p.n_occ = so;
      p.n_free = sf;
      for (int i = 0; i < 40; ++i) {
        const int b = int(rng() % nb);
        p.n_occ[b] = uint8_t(rng() % 3);
        p.n_free[b] = uint8_t(rng() % (9 - p.n_occ[b]));
      }
    }
    CompleteLabels lab = labels_of(p);
    CompleteFit fresh, next;
    std::vector<float> cf(d), cn(d);
    REQUIRE(complete_solve(p.model(), gram, lab, base.prior.data(), 0.3f, scratch.data(),
                           scratch.size(), cf.data(), &fresh) == Status::kOk);
    REQUIRE(complete_solve_next(p.model(), gram, lab, base.prior.data(), 0.3f, &st, work.data(),
                                work.size(), cn.data(), &next) == Status::kOk);
    INFO("candidate " << c);
    if (c == 0) {
      CHECK(cn == cf);
      CHECK(next.residual == fresh.residual);
    }
    for (int j = 0; j < d; ++j) CHECK(cn[j] == Approx(cf[j]).margin(1e-3));
    CHECK(next.residual == Approx(fresh.residual).epsilon(1e-3).margin(1e-5));
    CHECK(next.res_occ == Approx(fresh.res_occ).epsilon(1e-3).margin(1e-5));
  }
}

// ---------------------------------------------------------------------------
// The fast paths against the scalar references, bit for bit, on every ISA
// this build and CPU run (the dispatch table's rows): the batched, tiled
// solve (complete_solve, complete_solve_next) against complete_solve_ref /
// complete_solve_next_ref, and the table-driven labels against
// complete_label_ref, over many random inputs.

#include <cstring>

#include "hbeo/kernels/isa.h"

namespace {

std::vector<Isa> isas() {
  std::vector<Isa> v;
  for (Isa i : {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon})
    if (isa_available(i)) v.push_back(i);
  return v;
}

struct IsaRestore {
  Isa was = isa_active();
  ~IsaRestore() { isa_force(was); }
};

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}
bool same_fit(const CompleteFit& a, const CompleteFit& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Next labels of a chain: a fresh random set, the last one with a few
// blocks changed, whole lines changed, or one block per line changed.
void next_labels(std::mt19937& rng, int g, int d, int kind, Problem* p) {
  const int gc = g / 2, nb = gc * gc * gc;
  auto set = [&](int b) {
    p->n_occ[b] = uint8_t(rng() % 4);
    p->n_free[b] = uint8_t(rng() % (9 - p->n_occ[b]));
  };
  if (kind == 0) {
    Problem q = random_problem(rng, g, d);
    p->n_occ = q.n_occ;
    p->n_free = q.n_free;
  } else if (kind == 1) {
    for (int i = 0; i < 1 + int(rng() % 60); ++i) set(int(rng() % nb));
  } else if (kind == 2) {
    for (int i = 0; i < 1 + int(rng() % 6); ++i) {
      const int line = int(rng() % (gc * gc));
      for (int bx = 0; bx < gc; ++bx) set(line * gc + bx);
    }
  } else {
    for (int line = 0; line < gc * gc; ++line)
      if (rng() % 3 == 0) set(line * gc + int(rng() % gc));
  }
}

}  // namespace

TEST_CASE("complete_solve and complete_solve_next give the reference's bits on every ISA") {
  IsaRestore restore;
  const int gs[] = {4, 8, 16, 32};
  const int ds[] = {1, 3, 7, 8, 16, 24, 40, 64};
  for (Isa isa : isas()) {
    REQUIRE(isa_force(isa));
    std::mt19937 rng(1234);
    for (int trial = 0; trial < 40; ++trial) {
      const int g = gs[trial % 4];
      const int d = ds[(trial / 4 + trial) % 8];
      Problem base = random_problem(rng, g, d);
      if (trial % 5 == 0) base.mean.clear();  // a model without a mean
      CompleteModel m = base.model();
      if (base.mean.empty()) m.mean = nullptr;
      CompleteGram gram;
      REQUIRE(complete_gram(m, &gram, gram_scratch()) == Status::kOk);
      const int nb = (g / 2) * (g / 2) * (g / 2);
      const float lambda = trial % 2 ? 0.1f : 2.0f;
      // One-shot solve.
      {
        CompleteLabels lab = labels_of(base);
        std::vector<float> s1(complete_solve_scratch_floats(d)), s2(s1.size());
        std::vector<float> c1(d), c2(d);
        CompleteFit f1, f2;
        const Status a = complete_solve(m, gram, lab, base.prior.data(), lambda, s1.data(),
                                        s1.size(), c1.data(), &f1);
        const Status b = complete_solve_ref(m, gram, lab, base.prior.data(), lambda, s2.data(),
                                            s2.size(), c2.data(), &f2);
        INFO(isa_name(isa) << " trial " << trial << " g " << g << " d " << d);
        REQUIRE(a == b);
        if (a == Status::kOk) {
          CHECK(same_bits(c1, c2));
          CHECK(same_fit(f1, f2));
        }
      }
      // A chain of candidates: the states must stay identical too.
      std::vector<float> sum_f(complete_state_floats(d)), sum_r(sum_f.size());
      std::vector<uint8_t> of(nb), ff(nb), orr(nb), fr(nb);
      CompleteState sf{sum_f.data(), of.data(), ff.data(), false};
      CompleteState sr{sum_r.data(), orr.data(), fr.data(), false};
      std::vector<float> wf(complete_work_floats(d)), wr(wf.size());
      Problem p = base;
      for (int c = 0; c < 8; ++c) {
        if (c > 0) next_labels(rng, g, d, int(rng() % 4), &p);
        CompleteLabels lab = labels_of(p);
        std::vector<float> c1(d), c2(d);
        CompleteFit f1, f2;
        const Status a = complete_solve_next(m, gram, lab, base.prior.data(), lambda, &sf,
                                             wf.data(), wf.size(), c1.data(), &f1);
        const Status b = complete_solve_next_ref(m, gram, lab, base.prior.data(), lambda, &sr,
                                                 wr.data(), wr.size(), c2.data(), &f2);
        INFO(isa_name(isa) << " trial " << trial << " g " << g << " d " << d << " candidate " << c);
        REQUIRE(a == b);
        CHECK(same_bits(sum_f, sum_r));
        CHECK(same_bits(of, orr));
        CHECK(same_bits(ff, fr));
        if (a == Status::kOk) {
          CHECK(same_bits(c1, c2));
          CHECK(same_fit(f1, f2));
        }
      }
    }
  }
}

TEST_CASE("complete_label with a scratch gives the reference's labels on every ISA") {
  IsaRestore restore;
  const int gs[] = {4, 8, 16, 32, 48, 64};
  const int sizes[] = {1, 5, 16, 64};
  for (Isa isa : isas()) {
    REQUIRE(isa_force(isa));
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    for (int trial = 0; trial < 120; ++trial) {
      const int g = gs[trial % 6];
      const int S = sizes[(trial / 6) % 4];
      std::vector<float> depth(size_t(S) * S);
      std::vector<uint8_t> mask(depth.size()), cls(depth.size());
      // A blob mask with depths; a few pixels with odd depths.
      const float cx = S * u01(rng), cy = S * u01(rng), rad = S * (0.2f + 0.5f * u01(rng));
      for (int v = 0; v < S; ++v)
        for (int u = 0; u < S; ++u) {
          const float dx = u + 0.5f - cx, dy = v + 0.5f - cy;
          const size_t px = size_t(v) * S + u;
          mask[px] = dx * dx + dy * dy < rad * rad || rng() % 17 == 0;
          depth[px] = mask[px] ? 0.6f * u01(rng) : -1.0f;
          if (rng() % 97 == 0) depth[px] = 0.0f;
        }
      complete_pixel_classes(mask.data(), S, cls.data());
      float R[9];
      if (trial % 7 == 0) {  // axis-aligned: voxel centres on pixel edges
        const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        std::memcpy(R, I, sizeof R);
      } else {
        const float r[3] = {3.0f * (u01(rng) - 0.5f), 3.0f * (u01(rng) - 0.5f),
                            3.0f * (u01(rng) - 0.5f)};
        so3_exp(r, R);
      }
      CompleteAlign a;
      a.center[0] = trial % 7 == 0 ? 0.0f : 0.2f * (u01(rng) - 0.5f);
      a.center[1] = trial % 7 == 0 ? 0.0f : 0.2f * (u01(rng) - 0.5f);
      a.side = trial % 7 == 0 ? 1.0f : 0.7f + 0.8f * u01(rng);
      a.z0 = trial % 7 == 0 ? -0.5f : -0.8f + 0.6f * u01(rng);
      const int gc = g / 2, nb = gc * gc * gc;
      std::vector<uint8_t> o1(nb, 77), f1(nb, 77), o2(nb, 55), f2(nb, 55);
      std::vector<float> scratch(depth.size());
      CompleteLabels l1, l2;
      l1.n_occ = o1.data();
      l1.n_free = f1.data();
      l2.n_occ = o2.data();
      l2.n_free = f2.data();
      REQUIRE(complete_label(depth.data(), cls.data(), S, g, R, a, &l1, scratch.data()) == Status::kOk);
      REQUIRE(complete_label_ref(depth.data(), cls.data(), S, g, R, a, &l2) == Status::kOk);
      INFO(isa_name(isa) << " trial " << trial << " g " << g << " size " << S);
      CHECK(same_bits(o1, o2));
      CHECK(same_bits(f1, f2));
      CHECK(l1.occupied == l2.occupied);
      CHECK(l1.free == l2.free);
      CHECK(l1.unknown == l2.unknown);
    }
  }
}
