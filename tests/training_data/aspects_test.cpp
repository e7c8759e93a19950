// hbeo-data aspects (aspects.h): the proportions of real meshes and of the
// procedural generators, on a temp manifest of boxes.
#include <catch2/catch.hpp>

#include "aspects.h"
#include "box_obj.h"
#include "temp_dir.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;
using hbeo::data::testing::box_obj;

TEST_CASE("aspects: quantiles by the nearest rank", "[aspects]") {
  std::vector<double> v;
  for (int i = 10; i >= 1; --i) v.push_back(i);
  double q[5];
  quantiles5(v, q);
  CHECK(q[0] == 1);
  CHECK(q[1] == 1);
  CHECK(q[2] == 5);
  CHECK(q[3] == 9);
  CHECK(q[4] == 10);
  quantiles5({}, q);
  CHECK(q[4] == 0);
  quantiles5({3.5}, q);
  CHECK((q[0] == 3.5 && q[2] == 3.5 && q[4] == 3.5));
  Proportions p;
  const double e[3] = {4.0, 1.0, 2.0}, z[3] = {0.0, 1.0, 1.0};
  REQUIRE(proportions_of(e, &p));
  CHECK(p.height == 0.25);
  CHECK(p.width == 0.5);
  CHECK_FALSE(proportions_of(z, &p));
}

TEST_CASE("aspects: real meshes by split against each generator version", "[aspects]") {
  TempDir d("hbeo_aspects_test");
  d.file("a.obj", box_obj(4.0, 1.2, 1.6));
  d.file("b.obj", box_obj(5.0, 2.0, 2.5));
  const std::string man = d.file(
      "m.tsv", "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n"
               "car-a\tcar\ttrain\tfa\tdir:.\ta.obj\tx,y,z\t-\tauto\n"
               "car-b\tcar\ttest\tfb\tdir:.\tb.obj\tx,y,z\t-\tauto\n"
               "car-c\tcar\ttrain\tfc\tdir:.\tb.obj\tx,y,z\t-\tauto\n");
  std::vector<ManifestEntry> entries;
  std::string err;
  REQUIRE(read_manifest(man, &entries, &err));
  AspectOptions o;
  o.base_dir = d.path;
  o.classes = {"car"};
  o.procedural = 25;
  std::vector<AspectRow> rows;
  REQUIRE(aspect_rows(entries, o, &rows, &err));
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].kind == "real train");
  CHECK(rows[0].count == 2);
  CHECK(rows[0].height_q[0] == Approx(0.3));
  CHECK(rows[0].height_q[4] == Approx(0.4));
  CHECK(rows[0].width_q[0] == Approx(0.4));
  CHECK(rows[0].width_q[4] == Approx(0.5));
  CHECK(rows[1].kind == "real val+test");
  CHECK(rows[1].count == 1);
  CHECK(rows[2].kind == "procedural v1");
  CHECK(rows[3].kind == "procedural v2");
  CHECK(rows[3].count == 25);
  CHECK(rows[3].height_q[0] <= rows[3].height_q[2]);
  CHECK(rows[3].height_q[2] <= rows[3].height_q[4]);
  const std::string t = format_aspect_rows(rows);
  CHECK(t.find("real train") != std::string::npos);
  CHECK(t.find("procedural v2") != std::string::npos);
  // A mesh that does not load is an error naming it.
  d.file("n.tsv", "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n"
                  "car-x\tcar\ttrain\tfx\tdir:.\tmissing.obj\tx,y,z\t-\tauto\n");
  entries.clear();
  REQUIRE(read_manifest(d.path + "/n.tsv", &entries, &err));
  rows.clear();
  CHECK_FALSE(aspect_rows(entries, o, &rows, &err));
  CHECK(err.find("missing.obj") != std::string::npos);
}
