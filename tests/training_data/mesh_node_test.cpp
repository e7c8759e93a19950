// One node of a scene file ("FILE#NODE" in the manifest's mesh column): only
// that node and its children, in its world transform (every parent's
// transform applied), through the loader and through a manifest row, plain
// and inside a zip; a name that matches no node or several, and a selector
// without a file or a name, are errors that say so.
#include <catch2/catch.hpp>

#include <zip.h>

#include "manifest.h"
#include "mesh.h"
#include "temp_dir.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;

namespace {

// Two OBJ objects: assimp makes one node of each `o` group.
const char* kTwoParts =
    "o part_a\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 0 1\n"
    "f 1 2 3\nf 1 3 4\n"
    "o part_b\n"
    "v 5 0 0\nv 7 0 0\nv 7 3 0\nv 5 0 1.5\n"
    "f 5 6 7\nf 5 7 8\n";

// A COLLADA scene: group (translate 0 0 -3) > car (translate 10 0 0, scale 2,
// a triangle) > wheel (translate 0 0 5, the same triangle); beside the group
// "other" (one triangle, with a child "dup"), a top-level "dup" and an
// "empty" node without geometry. The triangle spans (0..1, 0..1, 0).
std::string scene_dae(const std::string& up = "Y_UP") {
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
         "  <asset><unit name=\"meter\" meter=\"1\"/><up_axis>" + up + "</up_axis></asset>\n"
         "  <library_geometries><geometry id=\"tri\" name=\"tri\"><mesh>\n"
         "    <source id=\"tri-pos\"><float_array id=\"tri-pos-array\" count=\"9\">0 0 0 1 0 0 0 1 0</float_array>\n"
         "      <technique_common><accessor source=\"#tri-pos-array\" count=\"3\" stride=\"3\">\n"
         "        <param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/>\n"
         "      </accessor></technique_common></source>\n"
         "    <vertices id=\"tri-vtx\"><input semantic=\"POSITION\" source=\"#tri-pos\"/></vertices>\n"
         "    <triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#tri-vtx\" offset=\"0\"/><p>0 1 2</p></triangles>\n"
         "  </mesh></geometry></library_geometries>\n"
         "  <library_visual_scenes><visual_scene id=\"Scene\" name=\"Scene\">\n"
         "    <node id=\"group\" name=\"group\"><translate>0 0 -3</translate>\n"
         "      <node id=\"car\" name=\"car\"><translate>10 0 0</translate><scale>2 2 2</scale>\n"
         "        <instance_geometry url=\"#tri\"/>\n"
         "        <node id=\"wheel\" name=\"wheel\"><translate>0 0 5</translate><instance_geometry url=\"#tri\"/></node>\n"
         "      </node>\n"
         "    </node>\n"
         "    <node id=\"other\" name=\"other\"><instance_geometry url=\"#tri\"/>\n"
         "      <node id=\"dup\" name=\"dup\"><translate>0 7 0</translate><instance_geometry url=\"#tri\"/></node>\n"
         "    </node>\n"
         "    <node id=\"dup\" name=\"dup\"><instance_geometry url=\"#tri\"/></node>\n"
         "    <node id=\"empty\" name=\"empty\"><translate>1 2 3</translate></node>\n"
         "  </visual_scene></library_visual_scenes>\n"
         "  <scene><instance_visual_scene url=\"#Scene\"/></scene>\n"
         "</COLLADA>\n";
}

void check_box(const Mesh& m, double x0, double y0, double z0, double x1, double y1, double z1) {
  Aabb b;
  std::string err;
  REQUIRE(mesh_bounds(m, &b, &err));
  CHECK(b.lo[0] == Approx(x0).margin(1e-6));
  CHECK(b.lo[1] == Approx(y0).margin(1e-6));
  CHECK(b.lo[2] == Approx(z0).margin(1e-6));
  CHECK(b.hi[0] == Approx(x1).margin(1e-6));
  CHECK(b.hi[1] == Approx(y1).margin(1e-6));
  CHECK(b.hi[2] == Approx(z1).margin(1e-6));
}

void write_zip(const std::string& path, const std::string& name, const std::string& text) {
  int zerr = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &zerr);
  REQUIRE(z);
  zip_source_t* s = zip_source_buffer(z, text.data(), text.size(), 0);
  REQUIRE(s);
  REQUIRE(zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE) >= 0);
  REQUIRE(zip_close(z) == 0);  // writes the archive while text is still alive
}

const char* kHeader = "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n";

}  // namespace

TEST_CASE("mesh node: FILE#NODE gives only that OBJ group", "[mesh][node]") {
  TempDir d("hbeo_mesh_node");
  const std::string obj = d.file("two.obj", kTwoParts);
  Mesh all, a, b;
  std::string err;
  REQUIRE(load_mesh_file(obj, &all, &err));
  check_box(all, 0, 0, 0, 7, 3, 1.5);
  REQUIRE(load_mesh_file(obj, &b, &err, "part_b"));
  CHECK(b.num_triangles() == 2);
  check_box(b, 5, 0, 0, 7, 3, 1.5);
  REQUIRE(load_mesh_file(obj, &a, &err, "part_a"));
  CHECK(a.num_triangles() == 2);
  check_box(a, 0, 0, 0, 1, 1, 1);

  std::string path, node;
  CHECK(split_node_selector("usr/share/x/furnitures.blend#IKEA_sofa_EKTORP", &path, &node));
  CHECK(path == "usr/share/x/furnitures.blend");
  CHECK(node == "IKEA_sofa_EKTORP");
  CHECK(split_node_selector("A.sh3f!in/b.obj#part b", &path, &node));
  CHECK(path == "A.sh3f!in/b.obj");
  CHECK(node == "part b");
  CHECK_FALSE(split_node_selector("A.sh3f!in/b.obj", &path, &node));
  CHECK(path == "A.sh3f!in/b.obj");
  CHECK(node.empty());

  // Through a manifest row (axis map and size auto as for any row), plain
  // and inside a zip.
  write_zip(d.path + "/parts.zip", "in/two.obj", kTwoParts);
  const std::string man = d.file("m.tsv", std::string(kHeader) +
                                              "b\tsofa\ttrain\tb\tdir:.\ttwo.obj#part_b\tx,z,-y\t-\tauto\n"
                                              "bz\tsofa\ttrain\tbz\tdir:.\tparts.zip!in/two.obj#part_b\tx,z,-y\t-\tauto\n"
                                              "all\tsofa\ttrain\tall\tdir:.\ttwo.obj\tx,z,-y\t-\tauto\n");
  std::vector<ManifestEntry> es;
  REQUIRE(read_manifest(man, &es, &err));
  REQUIRE(es.size() == 3);
  CHECK(es[0].mesh == "two.obj#part_b");
  for (int i = 0; i < 2; ++i) {
    INFO(es[size_t(i)].name);
    Mesh m;
    float size[3];
    REQUIRE(load_entry_mesh(es[size_t(i)], "", d.path, &m, size, &err));
    CHECK(m.num_triangles() == 2);
    CHECK(size[0] == Approx(2.0));  // x
    CHECK(size[1] == Approx(1.5));  // z
    CHECK(size[2] == Approx(3.0));  // y
  }
  Mesh m;
  float size[3];
  REQUIRE(load_entry_mesh(es[2], "", d.path, &m, size, &err));
  CHECK(m.num_triangles() == 4);
  CHECK(size[0] == Approx(7.0));
}

TEST_CASE("mesh node: a node is taken with its children in its world transform", "[mesh][node]") {
  TempDir d("hbeo_mesh_node");
  const std::string dae = d.file("scene.dae", scene_dae());
  Mesh m;
  std::string err;
  // car: group's translate and its own translate and scale; wheel inside.
  REQUIRE(load_mesh_file(dae, &m, &err, "car"));
  CHECK(m.num_triangles() == 2);
  check_box(m, 10, 0, -3, 12, 2, 7);
  // wheel alone: every parent's transform (group, car) applied to it.
  REQUIRE(load_mesh_file(dae, &m, &err, "wheel"));
  CHECK(m.num_triangles() == 1);
  check_box(m, 10, 0, 7, 12, 2, 7);
  REQUIRE(load_mesh_file(dae, &m, &err, "group"));
  CHECK(m.num_triangles() == 2);
  check_box(m, 10, 0, -3, 12, 2, 7);

  // The root's own transform too: assimp turns a Z-up file to Y up in the
  // root node, (x, y, z) -> (x, z, -y), and the whole-file load has it.
  const std::string zup = d.file("zup.dae", scene_dae("Z_UP"));
  Mesh whole, group;
  REQUIRE(load_mesh_file(zup, &group, &err, "group"));
  check_box(group, 10, -3, -2, 12, 7, 0);
  REQUIRE(load_mesh_file(zup, &whole, &err));
  CHECK(whole.num_triangles() == 5);
  check_box(whole, 0, -3, -8, 12, 7, 0);
}

TEST_CASE("mesh node: no match, several matches, nothing under the node, a bad selector", "[mesh][node]") {
  TempDir d("hbeo_mesh_node");
  const std::string dae = d.file("scene.dae", scene_dae());
  const std::string obj = d.file("two.obj", kTwoParts);
  Mesh m;
  std::string err;
  CHECK_FALSE(load_mesh_file(obj, &m, &err, "part_c"));
  CHECK(err == obj + ": no node named 'part_c' in the scene (top-level nodes: 'part_a', 'part_b')");
  CHECK_FALSE(load_mesh_file(dae, &m, &err, "Car"));  // names match exactly
  CHECK(err == dae + ": no node named 'Car' in the scene (top-level nodes: 'group', 'other', 'dup', 'empty')");
  CHECK_FALSE(load_mesh_file(dae, &m, &err, "dup"));
  CHECK(err == dae + ": 2 nodes are named 'dup'; a node selected with '#' must have a name of its own in the scene");
  CHECK_FALSE(load_mesh_file(dae, &m, &err, "empty"));
  CHECK(err == dae + ": no triangles under node 'empty'");

  // Through a manifest row the error names the row's object.
  const std::string man = d.file("m.tsv", std::string(kHeader) +
                                              "c\tsofa\ttrain\tc\tdir:.\ttwo.obj#part_c\tx,y,z\t-\tauto\n");
  std::vector<ManifestEntry> es;
  REQUIRE(read_manifest(man, &es, &err));
  float size[3];
  CHECK_FALSE(load_entry_mesh(es[0], "", d.path, &m, size, &err));
  CHECK(err == "c: " + d.path + "/./two.obj: no node named 'part_c' in the scene (top-level nodes: 'part_a', "
               "'part_b')");

  // A selector without a node name or without a file is refused where the
  // manifest is read.
  for (const char* mesh : {"two.obj#", "#part_a"}) {
    INFO(mesh);
    const std::string bad = d.file("bad.tsv", std::string(kHeader) + "c\tsofa\ttrain\tc\tdir:.\t" + mesh +
                                                  "\tx,y,z\t-\tauto\n");
    CHECK_FALSE(read_manifest(bad, &es, &err));
    CHECK(err == bad + ": line 2: mesh '" + mesh + "': a node selector is FILE#NODE, with a file before the '#' "
                 "and a node name after it");
  }
}
