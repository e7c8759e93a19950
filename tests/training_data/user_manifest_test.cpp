// A new user's own manifest: class names checked (unknown: an error naming
// the row; another case: the known class, with a note), the mesh's unit in
// the size column, each object's metric size reported and checked against
// its class's plausible range, and the labelled preview.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "manifest.h"
#include "pipeline.h"
#include "preview.h"
#include "procedural.h"
#include "render.h"
#include "box_obj.h"
#include "temp_dir.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;
using hbeo::data::testing::box_obj;

namespace {

const char* kHeader = "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n";


BuildOptions tiny(const std::string& manifest, const std::string& out) {
  BuildOptions o;
  o.manifest = manifest;
  o.out = out;
  o.procedural_per_class = 0;
  o.test_views = 2;
  o.views_per_object = 2;
  o.threads = 1;
  o.quiet = true;
  return o;
}

bool has(const std::vector<std::string>& v, const std::string& part) {
  return std::any_of(v.begin(), v.end(), [&](const std::string& s) { return s.find(part) != std::string::npos; });
}

}  // namespace

TEST_CASE("user manifest: an unknown class is an error naming the row, the class and the known classes",
          "[manifest][user]") {
  TempDir d("hbeo_user_manifest");
  d.file("box.obj", box_obj(4.5, 1.5, 1.8));
  const std::string man = d.file("m.tsv", std::string("# mine\n") + kHeader +
                                              "car-a\tcar\ttest\tca\tdir:.\tbox.obj\tx,y,z\t-\tauto\n"
                                              "boat-a\tboat\ttest\tba\tdir:.\tbox.obj\tx,y,z\t-\tauto\n");
  BuildReport rep;
  std::string err;
  CHECK_FALSE(build_dataset(tiny(man, d.path + "/a.hbds"), &rep, &err));
  CHECK(err.find(man + ":4: unknown class 'boat' (boat-a)") != std::string::npos);
  CHECK(err.find("known classes: car, airplane, sofa, chair, table, bed") != std::string::npos);
  CHECK(err.find("--classes") != std::string::npos);
  // Named in --classes it is a class of the user's own and builds.
  BuildOptions o = tiny(man, d.path + "/b.hbds");
  o.classes = {"car", "boat"};
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(rep.objects == 2);
  // The same check where the entries come from elsewhere (hbeo-eval).
  std::vector<ManifestEntry> es;
  REQUIRE(read_manifest(man, &es, &err));
  std::vector<std::string> notes;
  CHECK_FALSE(resolve_classes(&es, {"car", "chair"}, &notes, &err));
  CHECK(err.find("m.tsv:4: unknown class 'boat'") != std::string::npos);
  CHECK(err.find("known classes: car, chair") != std::string::npos);
}

TEST_CASE("user manifest: a class in another case is read as the known class, with a note", "[manifest][user]") {
  TempDir d("hbeo_user_manifest");
  d.file("plane.obj", box_obj(30, 8, 28));
  const std::string man = d.file("m.tsv", std::string(kHeader) +
                                              "plane-a\tAirplane\ttest\tpa\tdir:.\tplane.obj\tx,y,z\t-\tauto\n"
                                              "plane-b\tAIRPLANE\ttrain\tpb\tdir:.\tplane.obj\tx,y,z\t-\tauto\n");
  BuildReport rep;
  std::string err;
  BuildOptions o = tiny(man, d.path + "/a.hbds");
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(rep.objects == 2);
  CHECK(has(rep.notes, man + ":2: class 'Airplane' read as 'airplane'"));
  CHECK(has(rep.notes, man + ":3: class 'AIRPLANE' read as 'airplane'"));
  Dataset ds;
  REQUIRE(read_dataset(o.out, &ds, &err));
  REQUIRE(ds.objects.size() == 2);
  CHECK(ds.classes[ds.objects[0].class_id] == "airplane");
  // A family on both sides of a split is still found once the spelling is known.
  const std::string man2 = d.file("m2.tsv", std::string(kHeader) +
                                                "plane-a\tAirplane\ttest\tsame\tdir:.\tplane.obj\tx,y,z\t-\tauto\n"
                                                "plane-b\tairplane\ttrain\tsame\tdir:.\tplane.obj\tx,y,z\t-\tauto\n");
  CHECK_FALSE(build_dataset(tiny(man2, d.path + "/b.hbds"), &rep, &err));
  CHECK(err.find("family 'same' is in two splits") != std::string::npos);
}

TEST_CASE("user manifest: rows of classes not in --classes are counted, and an all-dropped manifest says so",
          "[manifest][user]") {
  TempDir d("hbeo_user_manifest");
  d.file("box.obj", box_obj(2, 0.9, 0.9));
  const std::string man = d.file("m.tsv", std::string(kHeader) +
                                              "sofa-a\tsofa\ttest\tsa\tdir:.\tbox.obj\tx,y,z\t-\tauto\n"
                                              "sofa-b\tsofa\ttest\tsb\tdir:.\tbox.obj\tx,y,z\t-\tauto\n");
  BuildOptions o = tiny(man, d.path + "/a.hbds");
  o.classes = {"car"};
  BuildReport rep;
  std::string err;
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err == "build: nothing to build: none of the manifest's 2 rows is of a class in --classes (car) and "
               "there are no procedural shapes");
  CHECK(has(rep.notes, "2 rows of classes not in --classes left out (sofa 2)"));
  o.procedural_per_class = 1;
  o.views_per_procedural = 1;
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(has(rep.notes, "2 rows of classes not in --classes left out (sofa 2)"));
}

TEST_CASE("user manifest: size auto:UNIT names the mesh's unit; sizes are reported and checked per class",
          "[manifest][user]") {
  ManifestEntry e;
  std::string err;
  REQUIRE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto", 2, &e, &err));
  CHECK(e.size_mode == SizeMode::kAuto);
  CHECK(e.unit_m == 1.0);
  REQUIRE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto:cm", 2, &e, &err));
  CHECK(e.unit_m == 0.01);
  CHECK(e.unit == "cm");
  REQUIRE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto:in", 2, &e, &err));
  CHECK(e.unit_m == 0.0254);
  REQUIRE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto:0.5", 2, &e, &err));
  CHECK(e.unit_m == 0.5);
  CHECK_FALSE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto:furlong", 7, &e, &err));
  CHECK(err.find("line 7") == 0);
  CHECK(err.find("m, dm, cm, mm") != std::string::npos);
  CHECK_FALSE(parse_manifest_line("a\tcar\ttest\tf\tdir:.\ta.obj\tx,y,z\t-\tauto:-2", 7, &e, &err));

  // The table of plausible sizes covers the standard classes.
  for (const auto& c : standard_classes()) {
    const ClassSize* p = plausible_size(c);
    REQUIRE(p);
    CHECK(p->lo_m > 0);
    CHECK(p->hi_m > p->lo_m);
  }
  CHECK(plausible_size("mug") == nullptr);

  // A car modelled in centimetres: as metres it is 450 m (a warning naming
  // the row and the unit), with auto:cm 4.5 m, the same voxels and views.
  TempDir d("hbeo_user_manifest");
  d.file("car_cm.obj", box_obj(450, 150, 180));
  const std::string plain = d.file("m.tsv", std::string(kHeader) + "car-a\tcar\ttest\tca\tdir:.\tcar_cm.obj\tx,y,z\t-\tauto\n");
  const std::string cm = d.file("cm.tsv", std::string(kHeader) + "car-a\tcar\ttest\tca\tdir:.\tcar_cm.obj\tx,y,z\t-\tauto:cm\n");
  BuildReport rep;
  BuildOptions o = tiny(plain, d.path + "/a.hbds");
  REQUIRE(build_dataset(o, &rep, &err));
  REQUIRE(rep.sizes.size() == 1);
  CHECK(rep.sizes[0] == "car-a (car): longest extent 450.0 m (size auto: mesh units taken as metres)");
  REQUIRE(rep.warnings.size() == 1);
  CHECK(rep.warnings[0].find(plain + ":2: car-a (car): longest extent 450.0 m is outside the plausible 2-7 m of a car") == 0);
  CHECK(rep.warnings[0].find("auto:cm") != std::string::npos);
  Dataset a, b;
  REQUIRE(read_dataset(o.out, &a, &err));
  CHECK(a.objects[0].metric_size[0] == Approx(450.0f));
  o = tiny(cm, d.path + "/b.hbds");
  REQUIRE(build_dataset(o, &rep, &err));
  REQUIRE(rep.sizes.size() == 1);
  CHECK(rep.sizes[0] == "car-a (car): longest extent 4.50 m (size auto:cm, 0.01 m per mesh unit)");
  CHECK(rep.warnings.empty());
  REQUIRE(read_dataset(o.out, &b, &err));
  CHECK(b.objects[0].metric_size[0] == Approx(4.5f));
  CHECK(b.objects[0].metric_size[2] == Approx(1.8f));
  CHECK(a.objects[0].voxels == b.objects[0].voxels);
  REQUIRE(a.views.size() == b.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) CHECK(a.views[i].depth == b.views[i].depth);
  // A catalog size outside the range: the warning points at the size column.
  const std::string given = d.file("g.tsv", std::string(kHeader) + "chair-a\tchair\ttest\tc\tdir:.\tcar_cm.obj\tx,y,z\t-\t45,90,50\n");
  REQUIRE(build_dataset(tiny(given, d.path + "/c.hbds"), &rep, &err));
  REQUIRE(rep.warnings.size() == 1);
  CHECK(rep.warnings[0].find("longest extent 90.0 m is outside the plausible 0.3-1.5 m of a chair; check the size column") !=
        std::string::npos);
}

TEST_CASE("the committed manifest parses unchanged: metres, known classes, catalog sizes within range",
          "[manifest][user]") {
  const std::string path = std::string(HBEO_SOURCE_DIR) + "/training/manifest/hbeo-v1.tsv";
  std::vector<ManifestEntry> es;
  std::string err;
  REQUIRE(read_manifest(path, &es, &err));
  CHECK(es.size() == 275);
  std::vector<std::string> notes;
  REQUIRE(resolve_classes(&es, standard_classes(), &notes, &err));
  CHECK(notes.empty());
  for (const auto& e : es) {
    INFO(e.name);
    CHECK(e.unit_m == 1.0);  // size auto: mesh units as metres, as before: the same metric sizes
    if (e.size_mode == SizeMode::kAuto) continue;
    std::string warning;
    size_report(e, std::max({e.size[0], e.size[1], e.size[2]}), &warning);
    CHECK(warning.empty());
  }
}

// The extra manifest's rows (--extra-manifest): the sweethome3d default
// catalog's sofas and chairs with catalog sizes in range, the Trigger Rally
// cars in metres, the MORSE furniture (one node of a Blender scene each, in
// metres); train only, pkg: sources, and no name or family shared with a row
// of hbeo-v1.tsv. The first eleven rows are those hbeo-v1swx16rm was built
// with (docs/data.md).
TEST_CASE("the committed extra manifest parses: train rows, own families", "[manifest][user]") {
  const std::string dir = std::string(HBEO_SOURCE_DIR) + "/training/manifest/";
  std::vector<ManifestEntry> es, v1;
  std::string err;
  REQUIRE(read_manifest(dir + "hbeo-v1-more.tsv", &es, &err));
  REQUIRE(read_manifest(dir + "hbeo-v1.tsv", &v1, &err));
  CHECK(es.size() == 28);
  int sh3d = 0, trigger = 0, morse = 0;
  for (size_t i = 0; i < es.size(); ++i) {
    const auto& e = es[i];
    INFO(e.name);
    CHECK(e.split == Split::kTrain);
    if (e.source == "pkg:sweethome3d") {
      ++sh3d;
      CHECK(i < 8);
      CHECK((e.cls == "sofa" || e.cls == "chair"));
      CHECK(e.size_mode == SizeMode::kFit);
      std::string warning;
      size_report(e, std::max({e.size[0], e.size[1], e.size[2]}), &warning);
      CHECK(warning.empty());
    } else if (e.source == "pkg:trigger-rally-data") {
      ++trigger;
      CHECK(i < 11);
      CHECK(e.cls == "car");
      CHECK(e.size_mode == SizeMode::kAuto);
      CHECK(e.unit_m == 1.0);
    } else {
      ++morse;
      CHECK(e.source == "pkg:morse-simulator-data");
      CHECK(e.cls != "car");
      CHECK(e.cls != "airplane");
      CHECK(e.size_mode == SizeMode::kAuto);
      CHECK(e.unit_m == 1.0);
      std::string path, node;
      CHECK(split_node_selector(e.mesh, &path, &node));
      CHECK(path.size() > 6);
      CHECK(path.compare(path.size() - 6, 6, ".blend") == 0);
    }
    for (const auto& o : v1) {
      CHECK(o.name != e.name);
      CHECK(o.family != e.family);
    }
  }
  CHECK(sh3d == 8);
  CHECK(trigger == 3);
  CHECK(morse == 17);
  v1.insert(v1.end(), es.begin(), es.end());
  std::vector<std::string> notes;
  CHECK(resolve_classes(&v1, standard_classes(), &notes, &err));
}

TEST_CASE("preview: labels give each object's name, class and size and each view's angles", "[preview]") {
  // The angles invert the view construction over a spread of views.
  SplitMix rng{7};
  for (int i = 0; i < 500; ++i) {
    const ViewAngles a = sample_view(&rng);
    if (std::fabs(a.elevation) > 1.5) continue;  // azimuth undefined straight above or below
    float r[3];
    axis_angle_from_rotation(view_rotation(a), r);
    const ViewAngles b = view_angles_of(r);
    const double daz = std::remainder(a.azimuth - b.azimuth, 2 * kPi);
    CHECK(std::fabs(daz) < 1e-4);
    CHECK(b.elevation == Approx(a.elevation).margin(1e-4));
    CHECK(b.roll == Approx(a.roll).margin(1e-4));
  }
  View v;
  axis_angle_from_rotation(view_rotation({0.0, 0.0, 0.0}), v.axis_angle);
  CHECK(view_label(v) == "az 0 el 0 roll 0");
  axis_angle_from_rotation(view_rotation({kPi / 2, kPi / 6, -0.1}), v.axis_angle);
  CHECK(view_label(v) == "az 90 el 30 roll -6");

  // A built file: one row per object with its label, a PNG written.
  TempDir d("hbeo_preview");
  d.file("box.obj", box_obj(4.5, 1.5, 1.8));
  const std::string man = d.file("m.tsv", std::string(kHeader) + "car-a\tcar\ttest\tca\tdir:.\tbox.obj\tx,y,z\t-\tauto\n");
  BuildOptions o = tiny(man, d.path + "/a.hbds");
  o.classes = {"car"};
  o.procedural_per_class = 1;
  o.views_per_procedural = 3;
  BuildReport rep;
  std::string err;
  REQUIRE(build_dataset(o, &rep, &err));
  Dataset ds;
  REQUIRE(read_dataset(o.out, &ds, &err));
  PreviewOptions po;
  po.views = 3;
  std::vector<std::string> rows;
  REQUIRE(write_preview(ds, d.path + "/p.png", po, &rows, &err));
  REQUIRE(rows.size() == 2);
  CHECK(rows[0] == "car-a  car  test  real, longest extent 4.50 m");
  CHECK(rows[1] == "proc-car-0000  car  train  procedural");
  std::ifstream png(d.path + "/p.png", std::ios::binary);
  char sig[8] = {};
  png.read(sig, 8);
  CHECK(std::string(sig + 1, 3) == "PNG");
  CHECK_FALSE(write_preview(ds, d.path + "/no/such/dir/p.png", po, &rows, &err));
}
