// A user's own manifest: dir: sources, only test rows, only the classes asked for.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "evaluate.h"

using namespace hbeo;
namespace fs = std::filesystem;

TEST_CASE("load_test_objects reads a dir: manifest, its test (or val) rows and classes", "[manifest]") {
  const fs::path root = fs::temp_directory_path() / "hbeo_eval_manifest_test";
  fs::remove_all(root);
  fs::create_directories(root / "meshes");
  {
    // A 2 x 1 x 0.5 m box (OBJ, 1-based faces).
    std::ofstream f(root / "meshes" / "box.obj");
    const double x = 1.0, y = 0.5, z = 0.25;
    for (int i = 0; i < 8; ++i)
      f << "v " << ((i & 1) ? x : -x) << " " << ((i & 2) ? y : -y) << " " << ((i & 4) ? z : -z) << "\n";
    const int q[6][4] = {{1, 3, 4, 2}, {5, 6, 8, 7}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 5, 7, 3}, {2, 4, 8, 6}};
    for (const auto& a : q) f << "f " << a[0] << " " << a[1] << " " << a[2] << " " << a[3] << "\n";
  }
  {
    std::ofstream f(root / "objects.tsv");
    f << "# my objects\n"
         "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n"
         "box-test\tcar\ttest\tbox\tdir:meshes\tbox.obj\tx,y,z\t-\tauto\n"
         "box-train\tcar\ttrain\tbox2\tdir:meshes\tbox.obj\tx,y,z\t-\tauto\n"
         "box-val\tcar\tval\tbox5\tdir:meshes\tbox.obj\tx,y,z\t-\tauto\n"
         "box-other\tmug\ttest\tbox3\tdir:meshes\tbox.obj\tx,y,z\t-\tauto\n"
         "box-missing\tcar\ttest\tbox4\tdir:meshes\tnone.obj\tx,y,z\t-\tauto\n";
  }
  std::vector<eval::EvalObject> objs;
  std::vector<std::string> skipped;
  std::string err;
  REQUIRE(eval::load_test_objects((root / "objects.tsv").string(), "", data::Split::kTest, {"car"}, &objs, &skipped, &err));
  REQUIRE(objs.size() == 1);
  CHECK(objs[0].name == "box-test");
  CHECK(objs[0].cls == "car");
  CHECK(objs[0].metric_scale == Approx(2.0));  // longest extent, metres
  double hi = 0;
  for (float v : objs[0].mesh.v) hi = std::max(hi, double(std::fabs(v)));
  CHECK(hi == Approx(0.5));  // canonical: longest half-extent 0.5
  REQUIRE(skipped.size() == 1);
  CHECK(skipped[0].find("box-missing") == 0);
  // All classes when none is asked for.
  objs.clear();
  skipped.clear();
  REQUIRE(eval::load_test_objects((root / "objects.tsv").string(), "", data::Split::kTest, {}, &objs, &skipped, &err));
  CHECK(objs.size() == 2);
  // The val split instead (to choose options without the test objects).
  objs.clear();
  skipped.clear();
  REQUIRE(eval::load_test_objects((root / "objects.tsv").string(), "", data::Split::kVal, {}, &objs, &skipped, &err));
  REQUIRE(objs.size() == 1);
  CHECK(objs[0].name == "box-val");
  // The train split (hbeo-eval --split train: a manifest the model never saw).
  objs.clear();
  skipped.clear();
  REQUIRE(eval::load_test_objects((root / "objects.tsv").string(), "", data::Split::kTrain, {}, &objs, &skipped, &err));
  REQUIRE(objs.size() == 1);
  CHECK(objs[0].name == "box-train");
  // A missing manifest is an error, not a crash.
  CHECK_FALSE(eval::load_test_objects((root / "nope.tsv").string(), "", data::Split::kTest, {}, &objs, &skipped, &err));
  CHECK_FALSE(err.empty());
  fs::remove_all(root);
}
