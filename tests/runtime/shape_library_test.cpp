// Shape retrieval (hbeo/shape_library.h, Estimator::set_shape_library): the
// packed layout against the byte grid, the retrieval against a brute-force
// IoU over random grids, the refusals, and the estimator raycasting the
// chosen exemplar.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "hbeo/shape_library.h"
#include "runtime_test_util.h"

using namespace rt_test;
namespace hk = hbeo::kernels;

namespace {

// Deterministic random byte grid: a box of random extent (so that grids
// overlap by varying amounts) with a sprinkle of noise voxels.
std::vector<uint8_t> random_grid(int g, uint64_t seed) {
  std::mt19937_64 r(seed);
  auto uni = [&](int n) { return int(r() % uint64_t(n)); };
  std::vector<uint8_t> occ(std::size_t(g) * g * g, 0);
  const int x0 = uni(g / 2), y0 = uni(g / 2), z0 = uni(g / 2);
  const int x1 = x0 + uni(g - x0), y1 = y0 + uni(g - y0), z1 = z0 + uni(g - z0);
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) occ[(std::size_t(z) * g + y) * g + x] = 1;
  for (int i = 0; i < g * g; ++i) occ[r() % occ.size()] ^= 1;
  return occ;
}

struct Library {
  int g;
  std::vector<std::vector<uint8_t>> grids;
  std::vector<uint8_t> classes;
  std::vector<uint8_t> bits;
  hbeo::ShapeLibrary lib;
  explicit Library(int grid) : g(grid) {}
  void add(const std::vector<uint8_t>& occ, uint8_t cls) {
    grids.push_back(occ);
    classes.push_back(cls);
    std::vector<uint8_t> w(std::size_t(hbeo::shape_library_bytes(g)));
    hbeo::shape_library_pack(occ.data(), g, w.data());
    bits.insert(bits.end(), w.begin(), w.end());
    lib = hbeo::ShapeLibrary{g, int(classes.size()), classes.data(), bits.data()};
  }
};

// The reference: IoU from the byte grids, in double; the first maximum.
int brute_force(const Library& L, const std::vector<uint8_t>& shape, int cls, double* best_iou) {
  int best = -1;
  double bi = 0.0;
  for (std::size_t e = 0; e < L.grids.size(); ++e) {
    if (L.classes[e] != cls) continue;
    long in = 0, un = 0;
    for (std::size_t v = 0; v < shape.size(); ++v) {
      in += shape[v] && L.grids[e][v];
      un += shape[v] || L.grids[e][v];
    }
    const double iou = un > 0 ? double(in) / double(un) : 0.0;
    if (in > 0 && iou > bi) {
      bi = iou;
      best = int(e);
    }
  }
  *best_iou = bi;
  return best;
}

// Two estimators on the default model with options o: `plain` has no shape
// library, `with` keeps the model's until a test sets its own.
struct PlainAndWith {
  Arena a{hbeo::arena_bytes(model::kModel)}, b{hbeo::arena_bytes(model::kModel)};
  hbeo::Estimator plain, with;
  explicit PlainAndWith(const hbeo::Options& o) {
    REQUIRE(plain.init(a.base, a.size, &model::kModel, o) == hbeo::Status::kOk);
    REQUIRE(plain.set_shape_library(nullptr) == hbeo::Status::kOk);
    REQUIRE(with.init(b.base, b.size, &model::kModel, o) == hbeo::Status::kOk);
  }
};

}  // namespace

TEST_CASE("shape library: packed exemplars build the byte grid's voxel grid", "[shape_library]") {
  for (int g : {4, 12, 20, 32, 64}) {
    for (uint64_t seed = 1; seed <= 6; ++seed) {
      INFO("g " << g << " seed " << seed);
      Library L(g);
      const std::vector<uint8_t> occ = random_grid(g, seed * 977 + uint64_t(g));
      L.add(random_grid(g, seed), 0);  // a neighbour, so index 1 is not the first word
      L.add(occ, 0);
      auto want = std::make_unique<hk::VoxelGrid>();
      auto got = std::make_unique<hk::VoxelGrid>();
      REQUIRE(hk::voxel_grid_build_u8(occ.data(), g, want.get()) == hbeo::Status::kOk);
      std::memset(got.get(), 0x5A, sizeof(hk::VoxelGrid));
      REQUIRE(hbeo::exemplar_grid(L.lib, 1, got.get()) == hbeo::Status::kOk);
      CHECK(got->g == want->g);
      CHECK(got->occupied == want->occupied);
      CHECK(std::memcmp(got->rows, want->rows, sizeof want->rows) == 0);
      CHECK(std::memcmp(got->brick_rows, want->brick_rows, sizeof want->brick_rows) == 0);
    }
  }
  Library L(32);
  L.add(random_grid(32, 3), 0);
  hk::VoxelGrid* none = nullptr;
  CHECK(hbeo::exemplar_grid(L.lib, 0, none) == hbeo::Status::kInvalidArgument);
  auto out = std::make_unique<hk::VoxelGrid>();
  CHECK(hbeo::exemplar_grid(L.lib, 1, out.get()) == hbeo::Status::kInvalidArgument);
  CHECK(hbeo::exemplar_grid(L.lib, -1, out.get()) == hbeo::Status::kInvalidArgument);
}

TEST_CASE("shape library: ranking is the brute-force IoU order of the class", "[shape_library]") {
  for (int g : {12, 32}) {
    for (uint64_t trial = 0; trial < 40; ++trial) {
      Library L(g);
      const int n = 1 + int(trial % 9);
      for (int e = 0; e < n; ++e) L.add(random_grid(g, trial * 131 + uint64_t(e)), uint8_t((trial + e) % 3));
      if (trial % 5 == 0) {  // a tie: the lower index wins
        const std::vector<uint8_t> first = L.grids[0];
        L.add(first, L.classes[0]);
      }
      const std::vector<uint8_t> shape = random_grid(g, trial * 7919 + 5);
      auto grid = std::make_unique<hk::VoxelGrid>();
      REQUIRE(hk::voxel_grid_build_u8(shape.data(), g, grid.get()) == hbeo::Status::kOk);
      for (int cls = 0; cls < 4; ++cls) {
        INFO("g " << g << " trial " << trial << " class " << cls);
        double want_iou = 0.0;
        const int want = brute_force(L, shape, cls, &want_iou);
        int top = -1;
        float iou = 0.0f;
        CHECK(hbeo::rank_exemplars(L.lib, *grid, cls, 1, &top, &iou) == (want >= 0 ? 1 : 0));
        if (want >= 0) {
          CHECK(top == want);
          CHECK(double(iou) == Approx(want_iou).margin(1e-6));
        }
        // rank_exemplars: the class's overlapping exemplars by IoU, best
        // first, the lower index on ties (a stable sort of the brute force).
        std::vector<std::pair<double, int>> all;
        for (std::size_t e = 0; e < L.grids.size(); ++e) {
          if (L.classes[e] != cls) continue;
          long in = 0, un = 0;
          for (std::size_t v = 0; v < shape.size(); ++v) {
            in += shape[v] && L.grids[e][v];
            un += shape[v] || L.grids[e][v];
          }
          if (in > 0) all.push_back({double(in) / double(un), int(e)});
        }
        std::stable_sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
        for (int max_n : {1, 3, 16}) {
          int idx[16];
          float ious[16];
          const int n = hbeo::rank_exemplars(L.lib, *grid, cls, max_n, idx, ious);
          CHECK(n == std::min<int>(max_n, int(all.size())));
          for (int j = 0; j < n; ++j) {
            CHECK(idx[j] == all[std::size_t(j)].second);
            CHECK(double(ious[j]) == Approx(all[std::size_t(j)].first).margin(1e-6));
          }
        }
      }
    }
  }
  // Nothing of the class overlaps: -1 and IoU 0.
  Library L(32);
  std::vector<uint8_t> a(32 * 32 * 32, 0), b(32 * 32 * 32, 0);
  a[0] = 1;
  b[1] = 1;
  L.add(a, 1);
  auto grid = std::make_unique<hk::VoxelGrid>();
  REQUIRE(hk::voxel_grid_build_u8(b.data(), 32, grid.get()) == hbeo::Status::kOk);
  int top = -1;
  CHECK(hbeo::rank_exemplars(L.lib, *grid, 1, 4, &top, nullptr) == 0);
  CHECK(top == -1);
}

TEST_CASE("shape library: refusals", "[shape_library]") {
  const auto& m = model::kModel;
  Library L(m.grid);
  L.add(random_grid(m.grid, 9), 0);
  const char* why = nullptr;
  CHECK(hbeo::validate_shape_library(&L.lib, m, &why) == hbeo::Status::kOk);
  CHECK(hbeo::validate_shape_library(nullptr, m, &why) == hbeo::Status::kInvalidArgument);
  hbeo::ShapeLibrary bad = L.lib;
  bad.grid = m.grid / 2;
  CHECK(hbeo::validate_shape_library(&bad, m, &why) == hbeo::Status::kInvalidArgument);
  CHECK(std::strstr(why, "grid") != nullptr);
  bad = L.lib;
  bad.count = 0;
  CHECK(hbeo::validate_shape_library(&bad, m, &why) == hbeo::Status::kInvalidArgument);
  bad = L.lib;
  bad.bits = nullptr;
  CHECK(hbeo::validate_shape_library(&bad, m, &why) == hbeo::Status::kInvalidArgument);
  std::vector<uint8_t> cls = {uint8_t(m.n_classes)};
  bad = L.lib;
  bad.classes = cls.data();
  CHECK(hbeo::validate_shape_library(&bad, m, &why) == hbeo::Status::kInvalidArgument);
  CHECK(std::strstr(why, "class") != nullptr);

  // A model's own library: checked with the model, in use from init on.
  hbeo::ModelDesc with_lib = m;
  with_lib.library = &L.lib;
  CHECK(hbeo::validate_model(&with_lib, &why) == hbeo::Status::kOk);
  hbeo::ModelDesc bad_lib = m;
  bad = L.lib;
  bad.grid = 8;
  bad_lib.library = &bad;
  CHECK(hbeo::validate_model(&bad_lib, &why) == hbeo::Status::kBadModel);
  CHECK(std::strstr(why, "library") != nullptr);
  {
    Arena a(hbeo::arena_bytes(with_lib));
    hbeo::Estimator own;
    REQUIRE(own.init(a.base, a.size, &with_lib) == hbeo::Status::kOk);
    CHECK(own.shape_library() == &L.lib);
    CHECK(own.init(a.base, a.size, &bad_lib) == hbeo::Status::kBadModel);
  }

  hbeo::Estimator est;
  CHECK(est.set_shape_library(&L.lib) == hbeo::Status::kNotReady);
  Arena a(hbeo::arena_bytes(m));
  REQUIRE(est.init(a.base, a.size, &m) == hbeo::Status::kOk);
  REQUIRE(est.set_shape_library(&L.lib) == hbeo::Status::kOk);
  bad = L.lib;
  bad.grid = 8;
  CHECK(est.set_shape_library(&bad) == hbeo::Status::kInvalidArgument);
  CHECK(est.shape_library() == &L.lib);  // the earlier one stays
  CHECK(est.set_shape_library(nullptr) == hbeo::Status::kOk);
  CHECK(est.shape_library() == nullptr);
  REQUIRE(est.set_shape_library(&L.lib) == hbeo::Status::kOk);
  REQUIRE(est.init(a.base, a.size, &m) == hbeo::Status::kOk);
  CHECK(est.shape_library() == m.library);  // init sets the model's again
}

namespace {

// The decoded shape of a frame as bytes (the grid the sampling steps raycast).
std::vector<uint8_t> decoded_bytes(const hbeo::Estimator& est) {
  const hk::VoxelGrid& dg = *est.frame().shape;
  const int g = dg.g;
  std::vector<uint8_t> out(std::size_t(g) * g * g, 0);
  for (int row = 0; row < g * g; ++row)
    for (int x = 0; x < g; ++x) out[std::size_t(row) * g + x] = (dg.rows[row] >> x) & 1u;
  return out;
}

bool same_answer(const hbeo::Result& a, const hbeo::Result& b) {
  if (a.n_top != b.n_top || a.steps_done != b.steps_done || a.refine_steps != b.refine_steps) return false;
  if (std::memcmp(&a.map, &b.map, sizeof a.map) != 0 || std::memcmp(&a.mle, &b.mle, sizeof a.mle) != 0) return false;
  for (int i = 0; i < a.n_top; ++i)
    if (std::memcmp(a.top[i].r_crop, b.top[i].r_crop, sizeof a.top[i].r_crop) != 0 ||
        a.top[i].log_post != b.top[i].log_post)
      return false;
  return true;
}

}  // namespace

TEST_CASE("shape retrieval: the decoded shape's own copy is picked and changes nothing else", "[shape_library]") {
  const auto& m = model::kModel;
  const int N = 30;
  hbeo::Options o;
  o.completion = false;  // the plain run then has no phase the retrieval replaces
  PlainAndWith pw(o);
  hbeo::Estimator &plain = pw.plain, &with = pw.with;
  int checked = 0;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    INFO(name);
    REQUIRE(plain.begin(f.view(), 3, N) == hbeo::Status::kOk);
    const int cls = plain.result().class_id;
    Library L(m.grid);
    for (int e = 0; e < 9; ++e) L.add(random_grid(m.grid, 500 + uint64_t(e)), uint8_t(e % m.n_classes));
    L.add(decoded_bytes(plain), uint8_t(cls));
    const int copy = L.lib.count - 1;
    REQUIRE(with.set_shape_library(&L.lib) == hbeo::Status::kOk);
    hbeo::Result rp, rw;
    REQUIRE(plain.estimate(f.view(), hbeo::Budget{N}, 3, &rp) == hbeo::Status::kOk);
    REQUIRE(with.estimate(f.view(), hbeo::Budget{N}, 3, &rw) == hbeo::Status::kOk);
    CHECK(rp.exemplar == -1);
    CHECK(rp.retrieval_steps == 0);
    CHECK(rw.exemplar == copy);
    CHECK(rw.exemplar_iou == 1.0f);
    CHECK(rw.retrieval_steps >= 1);
    CHECK(rw.completion_steps == 0);
    CHECK(same_answer(rp, rw));
    ++checked;
  }
  CHECK(checked == 4);
}

TEST_CASE("shape retrieval: the phase picks the exemplar with the best candidate", "[shape_library]") {
  const auto& m = model::kModel;
  const int N = 40;
  hbeo::Options o;
  o.refine_steps = 0;
  o.retrieval_candidates = 4;
  PlainAndWith pw(o);
  hbeo::Estimator &plain = pw.plain, &est = pw.with;
  int differs = 0;
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    INFO(name);
    REQUIRE(plain.begin(f.view(), 5, N) == hbeo::Status::kOk);
    const int cls = plain.result().class_id;
    const std::vector<uint8_t> dec = decoded_bytes(plain);
    // Exemplars of the class: the decoded shape thinned in three ways, and
    // random boxes; one of another class.
    Library L(m.grid);
    L.add(random_grid(m.grid, 91), uint8_t((cls + 1) % m.n_classes));
    for (int k = 0; k < 3; ++k) {
      std::vector<uint8_t> v = dec;
      for (std::size_t i = 0; i < v.size(); ++i)
        if ((i / std::size_t(m.grid)) % std::size_t(3 + k) == 0) v[i] = 0;
      L.add(v, uint8_t(cls));
    }
    for (int e = 0; e < 3; ++e) L.add(random_grid(m.grid, 700 + uint64_t(e)), uint8_t(cls));
    REQUIRE(est.set_shape_library(&L.lib) == hbeo::Status::kOk);
    hbeo::Result rp;
    REQUIRE(plain.estimate(f.view(), hbeo::Budget{N}, 5, &rp) == hbeo::Status::kOk);

    REQUIRE(est.begin(f.view(), 5, N) == hbeo::Status::kOk);
    for (int i = 0; i < N; ++i) REQUIRE(est.step() == hbeo::Status::kOk);
    // The sampling steps raycast the decoded shape: the plain run's samples.
    hbeo::Result sampled = est.result();
    CHECK(sampled.exemplar == -1);
    hbeo::Candidate c;
    float best = -1e30f;
    int best_step = -1, steps = 0;
    std::vector<float> per;
    while (est.step(&c) == hbeo::Status::kOk) {
      ++steps;
      CHECK(est.result().retrieval_steps == steps);
      per.push_back(c.log_post);
      if (c.log_post > best) {
        best = c.log_post;
        best_step = steps - 1;
      }
    }
    const hbeo::Result& r = est.result();
    CHECK(steps == 4);  // 4 of the 6 exemplars of the class (by IoU)
    CHECK(r.completion_steps == 0);
    REQUIRE(best_step >= 0);
    CHECK(r.exemplar >= 1);
    CHECK(L.classes[std::size_t(r.exemplar)] == cls);
    CHECK(r.top[0].log_post == best);
    for (int i = 1; i < r.n_top; ++i) CHECK(r.top[i].log_post <= r.top[i - 1].log_post);
    // The same candidates, re-ranked.
    CHECK(r.n_top == sampled.n_top);
    for (int i = 0; i < r.n_top; ++i) {
      bool found = false;
      for (int j = 0; j < sampled.n_top; ++j)
        found = found || std::memcmp(r.top[i].r_crop, sampled.top[j].r_crop, sizeof r.top[i].r_crop) == 0;
      CHECK(found);
    }
    CHECK(std::memcmp(&r.mle, &rp.mle, sizeof r.mle) == 0);
    differs += same_answer(r, rp) ? 0 : 1;
    // run() gives the same bits as step().
    hbeo::Result whole;
    REQUIRE(est.estimate(f.view(), hbeo::Budget{N}, 5, &whole) == hbeo::Status::kOk);
    CHECK(hbeo::result_hash(whole) == hbeo::result_hash(r));
    CHECK(whole.retrieval_steps == 4);
  }
  CHECK(differs >= 1);  // an exemplar other than the decoded shape changes the answer
}

TEST_CASE("shape retrieval: deadline, known shape, other classes, paper preset", "[shape_library]") {
  const auto& m = model::kModel;
  const int N = 20;
  Arena a(hbeo::arena_bytes(m));
  hbeo::Estimator est;
  hbeo::Options five;
  five.retrieval_candidates = 5;
  REQUIRE(est.init(a.base, a.size, &m, five) == hbeo::Status::kOk);
  Frame f;
  REQUIRE(load_frame(kFrameNames[3], &f));
  REQUIRE(est.begin(f.view(), 2, N) == hbeo::Status::kOk);
  const int cls = est.result().class_id;
  const std::vector<uint8_t> dec = decoded_bytes(est);
  Library L(m.grid);
  for (int e = 0; e < 5; ++e) L.add(random_grid(m.grid, 40 + uint64_t(e)), uint8_t(cls));
  L.add(dec, uint8_t(cls));
  REQUIRE(est.set_shape_library(&L.lib) == hbeo::Status::kOk);
  // The clock is read before every selection step.
  for (int done : {0, 2, 4}) {
    CountingClock clock;
    hbeo::Result r;
    INFO("selection steps before the deadline: " << done);
    CHECK(est.estimate(f.view(), clock.budget(N, uint64_t(N + done + 1)), 2, &r) == hbeo::Status::kDeadline);
    CHECK(r.status == hbeo::Status::kDeadline);
    CHECK(r.retrieval_steps == done);
    CHECK(r.exemplar == -1);
    for (float v : r.map.r) CHECK(std::isfinite(v));
  }
  hbeo::Result full;
  REQUIRE(est.estimate(f.view(), hbeo::Budget{N}, 2, &full) == hbeo::Status::kOk);
  CHECK(full.retrieval_steps == 5);
  CHECK(full.exemplar >= 0);
  // A library set after begin() leaves that frame's phase to the one it began with.
  REQUIRE(est.begin(f.view(), 2, N) == hbeo::Status::kOk);
  Library tiny(m.grid);
  tiny.add(dec, uint8_t(cls));
  REQUIRE(est.set_shape_library(&tiny.lib) == hbeo::Status::kOk);
  REQUIRE(est.run() == hbeo::Status::kOk);
  CHECK(hbeo::result_hash(est.result()) == hbeo::result_hash(full));
  REQUIRE(est.set_shape_library(&L.lib) == hbeo::Status::kOk);
  // A known shape is the caller's: no selection.
  auto ex = std::make_unique<hk::VoxelGrid>();
  REQUIRE(hbeo::exemplar_grid(L.lib, 0, ex.get()) == hbeo::Status::kOk);
  REQUIRE(est.begin(f.view(), 2, N, ex.get()) == hbeo::Status::kOk);
  REQUIRE(est.run() == hbeo::Status::kOk);
  CHECK(est.result().retrieval_steps == 0);
  CHECK(est.result().exemplar == -1);
  // No exemplar of the predicted class: the defaults as without a library.
  hbeo::Result none, other_r;
  REQUIRE(est.set_shape_library(nullptr) == hbeo::Status::kOk);
  REQUIRE(est.estimate(f.view(), hbeo::Budget{N}, 2, &none) == hbeo::Status::kOk);
  Library other(m.grid);
  other.add(dec, uint8_t((cls + 1) % m.n_classes));
  REQUIRE(est.set_shape_library(&other.lib) == hbeo::Status::kOk);
  REQUIRE(est.estimate(f.view(), hbeo::Budget{N}, 2, &other_r) == hbeo::Status::kOk);
  CHECK(other_r.retrieval_steps == 0);
  CHECK(hbeo::result_hash(other_r) == hbeo::result_hash(none));
  // The paper's preset does not retrieve; the option is bounded.
  hbeo::Estimator paper;
  REQUIRE(paper.init(a.base, a.size, &m, hbeo::Options::paper()) == hbeo::Status::kOk);
  REQUIRE(paper.set_shape_library(&L.lib) == hbeo::Status::kOk);
  hbeo::Result rp;
  REQUIRE(paper.estimate(f.view(), hbeo::Budget{N}, 2, &rp) == hbeo::Status::kOk);
  CHECK(rp.retrieval_steps == 0);
  hbeo::Options bad;
  bad.retrieval_candidates = hbeo::kMaxRetrievalCandidates + 1;
  CHECK(paper.init(a.base, a.size, &m, bad) == hbeo::Status::kInvalidArgument);
  bad.retrieval_candidates = -1;
  CHECK(paper.init(a.base, a.size, &m, bad) == hbeo::Status::kInvalidArgument);
  // Modes that do not render drop it.
  hbeo::Options lik;
  lik.mode = hbeo::Mode::kLikelihood;
  REQUIRE(paper.init(a.base, a.size, &m, lik) == hbeo::Status::kOk);
  CHECK(paper.options().retrieval_candidates == 0);
  CHECK(a.guard_intact());
}
