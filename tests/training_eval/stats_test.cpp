// Evaluation statistics against hand-computed values.
#include <catch2/catch.hpp>

#include <cmath>

#include "evaluate.h"
#include "stats.h"

using namespace hbeo::eval;

TEST_CASE("t quantiles match the tables", "[stats]") {
  // Two-sided 95 %: t_{0.975, dof} from any statistics table.
  CHECK(t_quantile_975(1) == Approx(12.7062).epsilon(1e-5));
  CHECK(t_quantile_975(4) == Approx(2.7764).epsilon(1e-4));
  CHECK(t_quantile_975(9) == Approx(2.2622).epsilon(1e-4));
  CHECK(t_quantile_975(29) == Approx(2.0452).epsilon(1e-4));
  CHECK(t_quantile_975(100000) == Approx(1.95997).epsilon(1e-4));
  CHECK(std::isnan(t_quantile_975(0)));
}

TEST_CASE("mean, 95 % interval, median and gross rate by hand", "[stats]") {
  // mean 6; deviations -5 -4 -3 -2 14, squares 250, s^2 = 62.5;
  // half-width = 2.7764 * sqrt(62.5 / 5) = 2.7764 * 3.5355 = 9.8161.
  const Summary s = summarize({1, 2, 3, 4, 20});
  CHECK(s.n == 5);
  CHECK(s.mean == Approx(6.0));
  CHECK(s.ci95 == Approx(2.776445 * std::sqrt(12.5)).epsilon(1e-5));
  CHECK(s.median == Approx(3.0));
  CHECK(s.gross_rate == Approx(0.2));
  // Strictly above 15 deg is gross: exactly 15 is not.
  const Summary g = summarize({15.0, 15.0001, 0.0, 30.0});
  CHECK(g.gross_rate == Approx(0.5));
  CHECK(g.median == Approx(15.00005));
  CHECK(g.mean == Approx(15.000025));
  const Summary one = summarize({7.0});
  CHECK(one.mean == 7.0);
  CHECK(std::isnan(one.ci95));
  CHECK(std::isnan(summarize({}).mean));
}

TEST_CASE("azimuth bins are centred on 0 and wrap", "[stats]") {
  // 4 bins of 90 deg: bin 0 = [-45, 45).
  CHECK(azimuth_bin(0.0, 4) == 0);
  CHECK(azimuth_bin(44.9, 4) == 0);
  CHECK(azimuth_bin(45.0, 4) == 1);
  CHECK(azimuth_bin(-45.0, 4) == 0);  // -45 is the closed edge of bin 0
  CHECK(azimuth_bin(-45.1, 4) == 3);
  CHECK(azimuth_bin(315.0, 4) == 0);
  CHECK(azimuth_bin(314.9, 4) == 3);
  CHECK(azimuth_bin(359.9, 4) == 0);
  CHECK(azimuth_bin(720.0 + 100.0, 4) == 1);
  CHECK(azimuth_bin(-360.0 + 100.0, 4) == 1);
  // 24 bins of 15 deg: 355 and 3 share the front bin, 8 does not.
  CHECK(azimuth_bin(355.0, 24) == azimuth_bin(3.0, 24));
  CHECK(azimuth_bin(8.0, 24) == 1);
  CHECK(azimuth_bin(352.4, 24) == 23);
}

TEST_CASE("elevation bins split [-90, 90]", "[stats]") {
  CHECK(elevation_bin(-90.0, 4) == 0);
  CHECK(elevation_bin(-45.1, 4) == 0);
  CHECK(elevation_bin(-45.0, 4) == 1);
  CHECK(elevation_bin(0.0, 4) == 2);
  CHECK(elevation_bin(89.9, 4) == 3);
  CHECK(elevation_bin(90.0, 4) == 3);
  CHECK(elevation_bin(29.9, 6) == 3);
  CHECK(elevation_bin(30.0, 6) == 4);
  CHECK(elevation_bin(-1.0, 12) == 5);
}

TEST_CASE("bin accuracy counts matching bins", "[stats]") {
  // Azimuth, 4 bins: (350 vs 10) same bin across the wrap, (40 vs 50) not,
  // (180 vs 200) same, (100 vs 300) not -> 2 / 4.
  CHECK(bin_accuracy({350, 40, 180, 100}, {10, 50, 200, 300}, 4, true) == Approx(0.5));
  // Elevation, 6 bins of 30: (10 vs 20) same, (-10 vs 10) not, (89 vs 61) same -> 2 / 3.
  CHECK(bin_accuracy({10, -10, 89}, {20, 10, 61}, 6, false) == Approx(2.0 / 3.0));
  CHECK(std::isnan(bin_accuracy({}, {}, 4, true)));
  CHECK(std::isnan(bin_accuracy({1}, {1, 2}, 4, true)));
}

TEST_CASE("clustered interval uses per-object means", "[stats]") {
  // Objects 7, 3, 9 with views {1, 3}, {10, 10, 10}, {4}: means 2, 10, 4 ->
  // mean 16/3, deviations -10/3, 14/3, -4/3, squares sum 312/9, s^2 = 52/3,
  // half-width = t(2) * sqrt(52/9) = 4.302653 * 2.403701.
  const std::vector<double> x = {1, 10, 3, 10, 4, 10};
  const std::vector<int> obj = {7, 3, 7, 3, 9, 3};
  CHECK(ci95_clustered(x, obj) == Approx(4.302653 * std::sqrt(52.0 / 9.0)).epsilon(1e-5));
  // One view per object: the plain interval.
  CHECK(ci95_clustered({1, 2, 3, 4, 20}, {0, 1, 2, 3, 4}) == Approx(summarize({1, 2, 3, 4, 20}).ci95));
  // One object: no interval.
  CHECK(std::isnan(ci95_clustered({1, 2, 3}, {5, 5, 5})));
  CHECK(std::isnan(ci95_clustered({1, 2}, {5})));
  CHECK(std::isnan(Summary{}.ci95_objects));
}

TEST_CASE("per-object figures: means, gross and > 90 degree shares, ordered by class then mean", "[stats]") {
  using namespace hbeo::eval;
  // Three objects over two classes; posterior error per view at N = 2 (index 1).
  struct V { const char* obj; const char* cls; float e; };
  const V vs[] = {{"a", "car", 10}, {"a", "car", 100}, {"b", "car", 20}, {"b", "car", 30},
                  {"c", "sofa", 170}, {"c", "sofa", 5}};
  std::vector<ViewRecord> recs;
  int idx = 0;
  for (const V& v : vs) {
    ViewRecord r;
    r.object = v.obj;
    r.cls = v.cls;
    r.track = "ortho";
    r.object_index = idx++ / 2;
    r.ok = true;
    r.curve[kPosteriorMap] = {180.0f, v.e};
    r.curve[kMdnOracle] = {50.0f, v.e / 2};
    recs.push_back(r);
  }
  ViewRecord other = recs[0];
  other.track = "sensor";  // another track: not counted
  recs.push_back(other);
  const TrackAggregate a = aggregate(recs, "ortho", 2, {});
  REQUIRE(a.objects.size() == 3);
  CHECK(a.objects[0].object == "a");  // car first (first-seen class), mean 55 before b's 25
  CHECK(a.objects[0].views == 2);
  CHECK(a.objects[0].posterior_mean == Approx(55.0));
  CHECK(a.objects[0].posterior_gross == Approx(0.5));
  CHECK(a.objects[0].posterior_flip == Approx(0.5));
  CHECK(a.objects[0].mdn_oracle_mean == Approx(27.5));
  CHECK(a.objects[0].known_shape_mean == -1.0);  // that row did not run
  CHECK(a.objects[1].object == "b");
  CHECK(a.objects[1].posterior_mean == Approx(25.0));
  CHECK(a.objects[1].posterior_gross == Approx(1.0));
  CHECK(a.objects[1].posterior_flip == Approx(0.0));
  CHECK(a.objects[2].object == "c");
  CHECK(a.objects[2].cls == "sofa");
  CHECK(a.objects[2].posterior_flip == Approx(0.5));
}
