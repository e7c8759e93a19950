// The symmetry-aware error (symmetry.h): rotation symmetry detected from an
// object's voxels on procedural shapes, the error's properties, the frame
// (a symmetric object's view at R_true g equals its view at R_true, so g is
// applied on the right), and the tables it adds to the report.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "procedural.h"
#include "render.h"
#include "report.h"
#include "symmetry.h"
#include "voxelize.h"

using namespace hbeo;
using namespace hbeo::eval;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
using M3 = std::array<double, 9>;

M3 mul(const M3& A, const M3& B) {
  M3 C{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) C[i * 3 + j] += A[i * 3 + k] * B[k * 3 + j];
  return C;
}

// The mesh normalised as the evaluator's objects are, voxelised at the
// known-shape rows' grid (32), its symmetry detected.
Symmetry detect(data::Mesh m, std::vector<uint8_t>* occ_out = nullptr) {
  double ext[3];
  std::string err;
  REQUIRE(data::normalize_canonical(&m, ext, &err));
  std::vector<uint8_t> occ;
  data::VoxelStats vs;
  REQUIRE(data::voxelize_solid(m, 32, &occ, &vs, &err));
  if (occ_out) *occ_out = occ;
  return detect_symmetry(occ, 32);
}

// A rectangular table: top 1.0 x 0.6, four legs; C2 about up only.
data::Mesh table_mesh() {
  data::Mesh m;
  data::add_box(&m, 0, 0.35, 0, 0.5, 0.03, 0.3);
  for (double sx : {-1.0, 1.0})
    for (double sz : {-1.0, 1.0}) data::add_box(&m, sx * 0.44, 0.0, sz * 0.25, 0.03, 0.33, 0.03);
  return m;
}

// A round table: a disc on a pedestal with a smaller foot; continuous about up, no flip.
data::Mesh round_table_mesh() {
  data::Mesh m;
  const double top[3] = {0, 0.35, 0}, stem[3] = {0, 0, 0}, foot[3] = {0, -0.33, 0};
  data::add_cylinder(&m, 1, top, 0.5, 0.03, 64);
  data::add_cylinder(&m, 1, stem, 0.06, 0.33, 64);
  data::add_cylinder(&m, 1, foot, 0.25, 0.03, 64);
  return m;
}

M3 random_rotation(data::SplitMix* rng) { return data::view_rotation(data::sample_view(rng)); }

}  // namespace

TEST_CASE("symmetry detection on procedural shapes", "[symmetry]") {
  SECTION("a box with distinct extents: the 180° turns about each axis (D2), not 90°") {
    data::Mesh m;
    data::add_box(&m, 0, 0, 0, 0.5, 0.3, 0.2);
    const Symmetry s = detect(m);
    CHECK(s.detected);
    CHECK(s.group == SymGroup::kD2);
    CHECK(s.iou_up180 > 0.99);
    CHECK(s.iou_up90 < 0.7);
  }
  SECTION("a box with a square footprint: C4 about up with the flips (D4)") {
    data::Mesh m;
    data::add_box(&m, 0, 0, 0, 0.4, 0.2, 0.4);
    CHECK(detect(m).group == SymGroup::kD4);
  }
  SECTION("a rectangular table: C2 about up") {
    const Symmetry s = detect(table_mesh());
    CHECK(s.group == SymGroup::kC2Up);
    CHECK(s.iou_front180 < 0.5);  // not upside down
  }
  SECTION("a cylinder: continuous about up (with the flip of its two equal ends)") {
    data::Mesh m;
    const double c[3] = {0, 0, 0};
    data::add_cylinder(&m, 1, c, 0.4, 0.3, 64);
    const Symmetry s = detect(m);
    CHECK(s.group == SymGroup::kDinfUp);
    CHECK(s.iou_up_min >= kSymIouContinuous);
  }
  SECTION("a round table: continuous about up, no flip") {
    const Symmetry s = detect(round_table_mesh());
    CHECK(s.group == SymGroup::kCinfUp);
  }
  SECTION("an L-shape: none") {
    data::Mesh m;
    data::add_box(&m, 0.0, -0.3, 0.0, 0.5, 0.15, 0.2);
    data::add_box(&m, -0.38, 0.1, 0.0, 0.12, 0.35, 0.2);
    const Symmetry s = detect(m);
    CHECK(s.group == SymGroup::kNone);
    CHECK(s.iou_up180 < 0.7);
  }
  SECTION("an empty grid is not called symmetric") {
    const Symmetry s = detect_symmetry(std::vector<uint8_t>(size_t(8 * 8 * 8), 0), 8);
    CHECK_FALSE(s.detected);
    CHECK(s.group == SymGroup::kNone);
  }
}

TEST_CASE("symmetry-aware error: >= 0, <= plain, invariant under R_est h, 0 at R_true g", "[symmetry]") {
  data::SplitMix rng{7};
  const SymGroup groups[] = {SymGroup::kNone,    SymGroup::kC2Up, SymGroup::kC4Up, SymGroup::kCinfUp,
                             SymGroup::kC2Front, SymGroup::kC2Side, SymGroup::kD2, SymGroup::kD4,
                             SymGroup::kDinfUp};
  for (SymGroup g : groups) {
    bool cont = false;
    const std::vector<M3> els = sym_elements(g, &cont);
    REQUIRE(!els.empty());
    for (int t = 0; t < 200; ++t) {
      const M3 Rt = random_rotation(&rng), Re = random_rotation(&rng);
      const double plain = geodesic_deg(Re.data(), Rt.data());
      const double e = sym_geodesic_deg(Re.data(), Rt.data(), g);
      CHECK(e >= 0);
      CHECK(e <= plain + 1e-9);
      if (g == SymGroup::kNone) CHECK(e == Approx(plain).margin(1e-9));
      // Right-multiplying the estimate by a group element changes nothing.
      std::vector<M3> hs = els;
      if (cont) hs.push_back(mul(els.back(), rot_y(2 * kPi * double(rng.next() % 1000) / 1000.0)));
      for (const M3& h : hs) {
        const M3 Reh = mul(Re, h);
        CHECK(sym_geodesic_deg(Reh.data(), Rt.data(), g) == Approx(e).margin(1e-7));
        // The truth's symmetric copies cost nothing.
        const M3 Rth = mul(Rt, h);
        CHECK(sym_geodesic_deg(Rth.data(), Rt.data(), g) == Approx(0).margin(1e-5));
      }
    }
  }
  SECTION("continuous groups: the closed form matches a fine sampling of the turn about up") {
    for (int t = 0; t < 50; ++t) {
      const M3 Rt = random_rotation(&rng), Re = random_rotation(&rng);
      double best = 1e9;
      for (int k = 0; k < 36000; ++k) {
        const M3 Rg = mul(Rt, rot_y(2 * kPi * k / 36000.0));
        best = std::min(best, geodesic_deg(Re.data(), Rg.data()));
      }
      const double e = sym_geodesic_deg(Re.data(), Rt.data(), SymGroup::kCinfUp);
      CHECK(e <= best + 1e-9);
      CHECK(e == Approx(best).margin(0.01));
    }
  }
}

TEST_CASE("symmetry frame: a C2 table seen at R_true Ry(pi) is the same image, error 0 symmetry-aware and 180 plain",
          "[symmetry]") {
  data::Mesh m = table_mesh();
  double ext[3];
  std::string err;
  REQUIRE(data::normalize_canonical(&m, ext, &err));
  std::vector<uint8_t> occ;
  const Symmetry s = detect(m, &occ);
  REQUIRE(s.group == SymGroup::kC2Up);
  data::OrthoRenderer ren;
  REQUIRE(ren.set_mesh(m, &err));
  const int res = 96;
  std::vector<float> d0(size_t(res) * res), d1(d0.size()), d2(d0.size());
  std::vector<uint8_t> m0(d0.size()), m1(d0.size()), m2(d0.size());
  data::SplitMix rng{3};
  for (int t = 0; t < 10; ++t) {
    const M3 Rt = random_rotation(&rng);
    const M3 right = mul(Rt, rot_y(kPi));  // R_true g: the object turned in its own frame
    const M3 left = mul(rot_y(kPi), Rt);   // g R_true: the camera turned instead
    ren.render(Rt, res, 1.8, d0.data(), m0.data());
    ren.render(right, res, 1.8, d1.data(), m1.data());
    ren.render(left, res, 1.8, d2.data(), m2.data());
    int diff_right = 0, diff_left = 0, px = 0;
    double depth_right = 0;
    for (size_t i = 0; i < d0.size(); ++i) {
      px += m0[i];
      diff_right += m0[i] != m1[i];
      diff_left += m0[i] != m2[i];
      if (m0[i] && m1[i]) depth_right = std::max(depth_right, double(std::fabs(d0[i] - d1[i])));
    }
    REQUIRE(px > 100);
    CHECK(diff_right <= px / 100);  // the same image (up to ties on pixel edges)
    CHECK(depth_right < 1e-3);
    CHECK(diff_left > px / 20);     // the other side is a different view
    CHECK(geodesic_deg(right.data(), Rt.data()) == Approx(180).margin(1e-6));
    CHECK(sym_geodesic_deg(right.data(), Rt.data(), s.group) == Approx(0).margin(1e-6));
    // The estimator's float poses go through the same function.
    float fr[9], ft[9];
    for (int i = 0; i < 9; ++i) {
      fr[i] = float(right[size_t(i)]);
      ft[i] = float(Rt[size_t(i)]);
    }
    CHECK(sym_geodesic_deg(fr, ft, s.group) < 0.05);
  }
}

namespace {

// Records of one track: a car (no symmetry) and a C2 table whose posterior
// answers are off by the half turn at N = 2.
std::vector<ViewRecord> sym_records() {
  std::vector<ViewRecord> recs;
  const struct {
    const char* obj;
    const char* cls;
    SymGroup g;
    float plain, sym;
  } vs[] = {{"car-a", "car", SymGroup::kNone, 10, 10},  {"car-a", "car", SymGroup::kNone, 20, 20},
            {"tbl-a", "table", SymGroup::kC2Up, 178, 2}, {"tbl-a", "table", SymGroup::kC2Up, 30, 30},
            {"tbl-b", "table", SymGroup::kNone, 5, 5}};
  int oi = 0;
  std::string last;
  for (const auto& v : vs) {
    ViewRecord r;
    if (!last.empty() && last != v.obj) ++oi;
    last = v.obj;
    r.object = v.obj;
    r.cls = v.cls;
    r.track = "ortho";
    r.object_index = oi;
    r.ok = true;
    r.sym.group = v.g;
    r.sym.detected = true;
    r.sym.iou_up180 = v.g == SymGroup::kNone ? 0.5 : 1.0;
    r.sym.iou_up90 = r.sym.iou_up_min = r.sym.iou_front180 = r.sym.iou_side180 = 0.2;
    for (int c : {int(kPosteriorMap), int(kDefaultMap), int(kMdnOracle)}) {
      r.curve[c] = {90.0f, v.plain};
      r.sym_curve[c] = {90.0f, v.sym};
      r.time[c] = {0.01f, 0.02f};
    }
    r.err_regression = v.plain;
    r.sym_err_regression = v.sym;
    r.time_regression = 0.001;
    recs.push_back(r);
  }
  return recs;
}

}  // namespace

TEST_CASE("report: symmetry-aware tables, paper-classes column, symmetry table, JSON fields", "[symmetry]") {
  const std::vector<ViewRecord> recs = sym_records();
  const std::vector<TrackAggregate> aggs = {aggregate(recs, "ortho", 2, {})};
  const TrackAggregate& a = aggs[0];
  REQUIRE(a.classes == std::vector<std::string>{"car", "table", kPaperClasses, "all"});
  const Row* post = nullptr;
  for (const auto& r : a.rows)
    if (r.key == "posterior_map" && r.n_steps == 2) post = &r;
  REQUIRE(post);
  CHECK(post->per_class.at("table").mean == Approx((178.0 + 30 + 5) / 3));
  CHECK(post->sym_per_class.at("table").mean == Approx((2.0 + 30 + 5) / 3));
  CHECK(post->sym_per_class.at(kPaperClasses).mean == Approx(15));
  CHECK(post->per_class.at(kPaperClasses).n == 2);
  CHECK(post->sym_per_class.at("all").gross_rate == Approx(0.4));
  CHECK(post->per_class.at("all").gross_rate == Approx(0.6));

  RunInfo info;
  info.options.steps = 2;
  info.objects = 3;
  const std::string md = results_markdown(info, aggs, {""}, FigureExample{}, "");
  CHECK(md.find("| car | table | paper classes | all |") != std::string::npos);
  CHECK(md.find("**Symmetry-aware mean error (deg)**") != std::string::npos);
  CHECK(md.find("**Symmetry-aware gross-error rate (> 15°)**") != std::string::npos);
  CHECK(md.find("*(plain 71.00)*") != std::string::npos);  // the table's plain mean beside its 12.33
  CHECK(md.find("### Rotation symmetry of the evaluated objects") != std::string::npos);
  CHECK(md.find("| tbl-a | table | C2 up | 1.00 |") != std::string::npos);
  CHECK(md.find("table: C2 up 1, none 1") != std::string::npos);

  const fs::path root = fs::temp_directory_path() / "hbeo_symmetry_test";
  fs::create_directories(root);
  std::string err;
  REQUIRE(write_summary_json((root / "summary.json").string(), aggs, &err));
  std::ifstream fs_((root / "summary.json").string());
  const nlohmann::json sj = nlohmann::json::parse(fs_);
  bool seen = false;
  for (const auto& r : sj["rows"])
    if (r["key"] == "posterior_map" && r["class"] == "table") {
      CHECK(r["sym_mean_deg"].get<double>() == Approx((2.0 + 30 + 5) / 3));
      CHECK(r["sym_gross_rate"].get<double>() == Approx(1.0 / 3));
      seen = true;
    }
  CHECK(seen);
  REQUIRE(write_json((root / "eval.json").string(), info, recs, aggs, &err));
  std::ifstream fe((root / "eval.json").string());
  const nlohmann::json ej = nlohmann::json::parse(fe);
  const auto& rows = ej["aggregates"][0]["rows"];
  bool row_seen = false;
  for (const auto& r : rows)
    if (r["key"] == "posterior_map") {
      CHECK(r["sym_classes"]["table"]["mean_deg"].get<double>() == Approx((2.0 + 30 + 5) / 3));
      row_seen = true;
    }
  CHECK(row_seen);
  const auto& rec = ej["records"][2];
  CHECK(rec["sym_group"] == "C2 up");
  CHECK(rec["sym_error_deg"]["posterior_map"]["2"].get<double>() == Approx(2));
  CHECK_FALSE(ej["records"][0].contains("sym_error_deg"));  // no group: the plain error is the answer
  bool obj_seen = false;
  for (const auto& o : ej["aggregates"][0]["objects"])
    if (o["object"] == "tbl-a") {
      CHECK(o["symmetry"]["group"] == "C2 up");
      CHECK(o["posterior_sym_mean_deg"].get<double>() == Approx(16));
      obj_seen = true;
    }
  CHECK(obj_seen);
  fs::remove_all(root);
}
