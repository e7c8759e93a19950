// A user's own objects through hbeo-eval: the manifest's classes checked and
// each object's metric size reported (load_eval_objects), the per-source and
// per-family groups beside the per-class ones (aggregate, eval.json), and a
// RESULTS section whose facts come from the run's objects.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run.h"

using namespace hbeo;
using namespace hbeo::eval;
namespace fs = std::filesystem;

namespace {

void box_obj(const fs::path& p, double x, double y, double z) {
  std::ofstream f(p);
  for (int i = 0; i < 8; ++i)
    f << "v " << ((i & 1) ? x : -x) / 2 << " " << ((i & 2) ? y : -y) / 2 << " " << ((i & 4) ? z : -z) / 2 << "\n";
  const int q[6][4] = {{1, 3, 4, 2}, {5, 6, 8, 7}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 5, 7, 3}, {2, 4, 8, 6}};
  for (const auto& a : q) f << "f " << a[0] << " " << a[1] << " " << a[2] << " " << a[3] << "\n";
}

bool has(const std::vector<std::string>& v, const std::string& part) {
  return std::any_of(v.begin(), v.end(), [&](const std::string& s) { return s.find(part) != std::string::npos; });
}

// Records of one track: object (class, source, family, size), posterior
// error at N = 2, ok.
struct V {
  const char* obj;
  const char* cls;
  const char* src;
  const char* fam;
  double size;
  float e;
  bool ok;
};

std::vector<ViewRecord> records(const std::vector<V>& vs, const char* track, bool groups) {
  std::vector<ViewRecord> recs;
  std::vector<std::string> names;
  for (const V& v : vs) {
    ViewRecord r;
    r.object = v.obj;
    r.cls = v.cls;
    r.track = track;
    if (std::find(names.begin(), names.end(), v.obj) == names.end()) names.push_back(v.obj);
    r.object_index = int(std::find(names.begin(), names.end(), v.obj) - names.begin());
    if (groups) {
      r.source = v.src;
      r.family = v.fam;
    }
    r.metric_size_m = v.size;
    r.ok = v.ok;
    if (v.ok) {
      r.curve[kPosteriorMap] = {90.0f, v.e};
      r.time[kPosteriorMap] = {0.01f, 0.02f};
    }
    recs.push_back(r);
  }
  return recs;
}

const std::vector<V> kViews = {
    {"car-a", "car", "dir:a", "fa", 4.5, 10, true},      {"car-a", "car", "dir:a", "fa", 4.5, 20, true},
    {"car-b", "car", "dir:b", "fb", 3.0, 40, true},      {"car-b", "car", "dir:b", "fb", 3.0, 2, true},
    {"car-c", "car", "dir:b", "fb", 5.5, 100, true},     {"plane-a", "airplane", "dir:a", "fa", 60, 0, false},
    {"plane-a", "airplane", "dir:a", "fa", 60, 0, false}, {"chair-a", "chair", "dir:b", "fc", 0.9, 5, true}};

}  // namespace

TEST_CASE("aggregate: per-source and per-family groups beside the classes, class numbers unchanged", "[groups]") {
  const TrackAggregate a = aggregate(records(kViews, "sensor", true), "sensor", 2, {});
  const TrackAggregate plain = aggregate(records(kViews, "sensor", false), "sensor", 2, {});
  const Row* post = nullptr;
  const Row* post_plain = nullptr;
  for (const auto& r : a.rows)
    if (r.key == "posterior_map" && r.n_steps == 2) post = &r;
  for (const auto& r : plain.rows)
    if (r.key == "posterior_map" && r.n_steps == 2) post_plain = &r;
  REQUIRE(post);
  REQUIRE(post_plain);
  // The per-class numbers are those of records without sources or families.
  REQUIRE(post->per_class.size() == post_plain->per_class.size());
  for (const auto& kv : post_plain->per_class) {
    CHECK(post->per_class.at(kv.first).mean == kv.second.mean);
    CHECK(post->per_class.at(kv.first).n == kv.second.n);
  }
  CHECK(post_plain->per_source.empty());
  CHECK(plain.sources.empty());
  // By source: dir:a has car-a's two views (the airplane's failed), dir:b four.
  REQUIRE(post->per_source.size() == 2);
  CHECK(post->per_source.at("dir:a").n == 2);
  CHECK(post->per_source.at("dir:a").mean == Approx(15.0));
  CHECK(post->per_source.at("dir:b").n == 4);
  CHECK(post->per_source.at("dir:b").mean == Approx((40 + 2 + 100 + 5) / 4.0));
  // By family, keyed class/family: the car and the airplane of "fa" apart.
  CHECK(post->per_family.at("car/fa").mean == Approx(15.0));
  CHECK(post->per_family.at("car/fb").n == 3);
  CHECK(post->per_family.count("airplane/fa") == 0);  // no view ran
  REQUIRE(a.sources.size() == 2);
  CHECK(a.sources[0].name == "dir:a");
  CHECK(a.sources[0].cls == "car,airplane");
  CHECK(a.sources[0].objects == 2);
  CHECK(a.sources[0].views == 4);
  CHECK(a.sources[0].failed == 2);
  CHECK(a.sources[0].objects_unevaluated == 1);
  REQUIRE(a.families.size() == 4);
  CHECK(a.families[1].name == "car/fb");
  CHECK(a.families[1].objects == 2);
  // Class groups: metric-size ranges of the evaluated objects and of the others.
  REQUIRE(a.class_groups.size() == 3);
  CHECK(a.class_groups[0].name == "car");
  CHECK(a.class_groups[0].size_lo_m == 3.0);
  CHECK(a.class_groups[0].size_hi_m == 5.5);
  CHECK(a.class_groups[1].name == "airplane");
  CHECK(a.class_groups[1].objects_unevaluated == 1);
  CHECK(a.class_groups[1].size_lo_m == -1);
  CHECK(a.class_groups[1].unevaluated_size_lo_m == 60);
  // Per object: source, family and size.
  REQUIRE_FALSE(a.objects.empty());
  CHECK(a.objects[0].source.rfind("dir:", 0) == 0);
  CHECK(a.objects[0].metric_size_m > 0);
}

TEST_CASE("eval.json and RESULTS: the groups, and facts from the run's objects only", "[groups]") {
  const fs::path root = fs::temp_directory_path() / "hbeo_eval_groups_test";
  fs::remove_all(root);
  fs::create_directories(root);
  const std::vector<TrackAggregate> aggs = {aggregate(records(kViews, "sensor", true), "sensor", 2, {})};
  RunInfo info;
  info.options.steps = 2;
  std::string err;
  REQUIRE(write_json((root / "eval.json").string(), info, records(kViews, "sensor", true), aggs, &err));
  std::ifstream f(root / "eval.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  const auto& t = j["aggregates"][0];
  bool found = false;
  for (const auto& r : t["rows"])
    if (r["key"] == "posterior_map" && r["n"] == 2) {
      found = true;
      CHECK(r["sources"]["dir:a"]["mean_deg"].get<double>() == Approx(15.0));
      CHECK(r["families"]["car/fb"]["n"].get<int>() == 3);
      CHECK(r["classes"]["car"]["n"].get<int>() == 5);
    }
  CHECK(found);
  CHECK(t["sources"].size() == 2);
  CHECK(t["families"].size() == 4);
  CHECK(t["class_groups"][1]["unevaluated_metric_size_m"][0].get<double>() == 60.0);
  CHECK(t["objects"][0].contains("source"));
  CHECK(j["records"][0]["source"] == "dir:a");

  const std::string md = results_markdown(info, aggs, {""}, FigureExample{}, "");
  CHECK(md.find("Metric sizes (longest extent) of this run's objects: car 3.00–5.50 m, airplane 60.0 m, "
                "chair 0.90 m.") != std::string::npos);
  CHECK(md.find("Objects with no view evaluated: airplane 1 of 1 (60.0 m).") != std::string::npos);
  CHECK(md.find("640×480 pinhole fx = fy = 525") != std::string::npos);
  CHECK(md.find("**By source and family**") != std::string::npos);
  CHECK(md.find("| dir:a | car,airplane | 2 | 2 | 15.00") != std::string::npos);
  CHECK(md.find("| car/fb | car | 2 | 3 |") != std::string::npos);
  // No claims about the project's own set whatever the objects.
  CHECK(md.find("tens of metres") == std::string::npos);
  CHECK(md.find("end for end") == std::string::npos);
  // Without sources or families (objects that name none) no group tables.
  const std::vector<TrackAggregate> plain = {aggregate(records(kViews, "sensor", false), "sensor", 2, {})};
  CHECK(results_markdown(info, plain, {""}, FigureExample{}, "").find("By source") == std::string::npos);
  fs::remove_all(root);
}

TEST_CASE("load_eval_objects: classes checked, sizes reported and warned, other classes counted", "[groups][manifest]") {
  const fs::path root = fs::temp_directory_path() / "hbeo_eval_load_test";
  fs::remove_all(root);
  fs::create_directories(root / "m");
  box_obj(root / "m" / "car_cm.obj", 450, 150, 180);
  box_obj(root / "m" / "chair.obj", 0.5, 0.9, 0.5);
  const std::string head = "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n";
  {
    std::ofstream f(root / "a.tsv");
    f << head << "car-m\tCar\ttest\tcm\tdir:m\tcar_cm.obj\tx,y,z\t-\tauto\n"
      << "car-cm\tcar\ttest\tcc\tdir:m\tcar_cm.obj\tx,y,z\t-\tauto:cm\n"
      << "chair-a\tchair\ttest\tch\tdir:m\tchair.obj\tx,y,z\t-\tauto\n"
      << "chair-b\tchair\ttrain\tcb\tdir:m\tchair.obj\tx,y,z\t-\tauto\n";
  }
  const std::string man = (root / "a.tsv").string();
  LoadedObjects lo;
  std::string err;
  REQUIRE(load_eval_objects(man, "", data::Split::kTest, {"car"}, &lo, &err));
  REQUIRE(lo.objects.size() == 2);
  CHECK(lo.objects[0].cls == "car");
  CHECK(lo.objects[0].source == "dir:m");
  CHECK(lo.objects[0].family == "cm");
  CHECK(lo.objects[0].metric_scale == Approx(450.0));
  CHECK(lo.objects[1].metric_scale == Approx(4.5));
  CHECK(has(lo.notes, man + ":2: class 'Car' read as 'car'"));
  CHECK(has(lo.notes, "1 test row of classes not evaluated left out (chair 1"));
  REQUIRE(lo.sizes.size() == 2);
  CHECK(lo.sizes[1] == "car-cm (car): longest extent 4.50 m (size auto:cm, 0.01 m per mesh unit)");
  REQUIRE(lo.warnings.size() == 1);
  CHECK(lo.warnings[0].find(man + ":2: car-m (car): longest extent 450.0 m is outside the plausible 2-7 m") == 0);
  // An unknown class is an error naming the row.
  {
    std::ofstream f(root / "b.tsv");
    f << head << "boat-a\tboat\ttest\tb\tdir:m\tchair.obj\tx,y,z\t-\tauto\n";
  }
  LoadedObjects lb;
  CHECK_FALSE(load_eval_objects((root / "b.tsv").string(), "", data::Split::kTest, {"car", "chair"}, &lb, &err));
  CHECK(err.find("b.tsv:2: unknown class 'boat' (boat-a); known classes: car, chair, airplane, sofa, table, bed") !=
        std::string::npos);
  fs::remove_all(root);
}
