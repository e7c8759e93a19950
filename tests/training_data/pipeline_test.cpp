// Manifest parsing, mesh loading and the build command end to end on tiny
// synthetic meshes written to a temp folder (no package cache needed), and
// clear errors for malformed inputs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <unistd.h>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/so3.h"

#include "manifest.h"
#include "box_obj.h"
#include "temp_dir.h"
#include "pipeline.h"
#include "procedural.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;
using hbeo::data::testing::box_obj;

namespace {


const char* kHeader = "name\tclass\tsplit\tfamily\tsource\tmesh\taxis\trotation\tsize\n";

// The options of the small builds below: a manifest, cars and chairs, two
// threads, no progress lines.
BuildOptions small_build(const std::string& manifest, const std::string& out) {
  BuildOptions o;
  o.manifest = manifest;
  o.out = out;
  o.classes = {"car", "chair"};
  o.threads = 2;
  o.quiet = true;
  return o;
}

std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

}  // namespace

TEST_CASE("manifest: lines parse into entries", "[manifest]") {
  ManifestEntry e;
  std::string err;
  REQUIRE(parse_manifest_line("a\tcar\ttest\tfam\tpkg:torcs-data\tx/y.acc\t-x,y,-z\t-\tauto", 3, &e, &err));
  CHECK(e.name == "a");
  CHECK(e.split == Split::kTest);
  CHECK(e.axis == std::array<double, 9>{-1, 0, 0, 0, 1, 0, 0, 0, -1});
  CHECK(e.size_mode == SizeMode::kAuto);
  REQUIRE(parse_manifest_line("b\tsofa\ttrain\tf\tdir:m\ta.sh3f!b.obj\tz,y,-x\t0,0,-1,0,1,0,1,0,0\tfit:1,0.8,2", 4, &e,
                              &err));
  CHECK(e.axis == std::array<double, 9>{0, 0, 1, 0, 1, 0, -1, 0, 0});
  CHECK(e.has_rotation);
  CHECK(e.rotation[2] == -1);
  CHECK(e.size_mode == SizeMode::kFit);
  CHECK(e.size[2] == 2);
}

TEST_CASE("manifest: malformed lines give errors with the line number", "[manifest]") {
  const char* bad[] = {
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t-",                       // 8 columns
      "a\tcar\tholdout\tfam\tpkg:p\tm\tx,y,z\t-\tauto",              // bad split
      "a\tcar\ttest\tfam\thttp:p\tm\tx,y,z\t-\tauto",                // bad source
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,x,z\t-\tauto",                 // not a permutation
      "a\tcar\ttest\tfam\tpkg:p\tm\t-x,y,z\t-\tauto",                // reflection
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y\t-\tauto",                   // two axes
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t1,0,0\tauto",             // short rotation
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t-\t1,2",                  // short size
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t-\tfit:1,-2,3",           // negative size
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t-\tnan,1,1",              // non-finite
      "a\t\ttest\tfam\tpkg:p\tm\tx,y,z\t-\tauto",                    // empty column
      "a\tcar\ttest\tfam\tpkg:p\tm\tx,y,z\t-\tauto\textra",          // 10 columns
  };
  for (const char* l : bad) {
    ManifestEntry e;
    std::string err;
    INFO(l);
    CHECK_FALSE(parse_manifest_line(l, 17, &e, &err));
    CHECK(err.find("line 17") != std::string::npos);
  }
  TempDir d("hbeo_pipeline_test");
  std::vector<ManifestEntry> es;
  std::string err;
  CHECK_FALSE(read_manifest(d.path + "/missing.tsv", &es, &err));
  CHECK(err.find("cannot open") != std::string::npos);
  CHECK_FALSE(read_manifest(d.file("noheader.tsv", "a\tcar\ttest\tf\tdir:.\tm\tx,y,z\t-\tauto\n"), &es, &err));
  CHECK(err.find("header") != std::string::npos);
  CHECK_FALSE(read_manifest(d.file("dup.tsv", std::string(kHeader) + "a\tcar\ttest\tf\tdir:.\tm\tx,y,z\t-\tauto\n" +
                                                   "a\tcar\ttest\tg\tdir:.\tm\tx,y,z\t-\tauto\n"),
                            &es, &err));
  CHECK(err.find("duplicate") != std::string::npos);
  // One design family on two sides of the split is a leak.
  CHECK_FALSE(read_manifest(d.file("leak.tsv", std::string(kHeader) + "a\tcar\ttest\tf\tdir:.\tm\tx,y,z\t-\tauto\n" +
                                                    "b\tcar\ttrain\tf\tdir:.\tm\tx,y,z\t-\tauto\n"),
                            &es, &err));
  CHECK(err.find("two splits") != std::string::npos);
  // The committed manifest parses and keeps test objects real (it has no procedural rows at all).
  REQUIRE(read_manifest(std::string(HBEO_SOURCE_DIR) + "/training/manifest/hbeo-v1.tsv", &es, &err));
  CHECK(es.size() > 200);
}

TEST_CASE("mesh loading: units, axis map, rotation and catalog fit", "[manifest]") {
  TempDir d("hbeo_pipeline_test");
  d.file("box.obj", box_obj(4.0, 1.0, 2.0));
  ManifestEntry e;
  std::string err;
  Mesh m;
  float size[3];
  // Measured extents in mesh units after the axis map (x,y,z) -> (z,y,-x).
  REQUIRE(parse_manifest_line("b\tcar\ttrain\tf\tdir:.\tbox.obj\tz,y,-x\t-\tauto", 1, &e, &err));
  REQUIRE(load_entry_mesh(e, "", d.path, &m, size, &err));
  CHECK(size[0] == Approx(2.0));
  CHECK(size[1] == Approx(1.0));
  CHECK(size[2] == Approx(4.0));
  // Rotation first (90 degrees about y), then fit to a catalog size.
  REQUIRE(parse_manifest_line("b\tcar\ttrain\tf\tdir:" + d.path + "\tbox.obj\tx,y,z\t0,0,1,0,1,0,-1,0,0\tfit:3,2,1", 1,
                              &e, &err));
  REQUIRE(load_entry_mesh(e, "", "/nonexistent", &m, size, &err));
  Aabb b;
  REQUIRE(mesh_bounds(m, &b, &err));
  CHECK(b.hi[0] - b.lo[0] == Approx(3.0));
  CHECK(b.hi[1] - b.lo[1] == Approx(2.0));
  CHECK(b.hi[2] - b.lo[2] == Approx(1.0));
  CHECK(size[0] == 3.0f);
}

TEST_CASE("mesh loading: missing cache, missing, unreadable and empty meshes are errors", "[manifest]") {
  TempDir d("hbeo_pipeline_test");
  d.file("garbage.obj", "this is not\x01\x02 a mesh \xff\n");
  d.file("empty.obj", "# nothing\nv 0 0 0\nv 1 0 0\n");
  d.file("lines.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2\nl 2 3\n");
  d.file("fake.sh3f", "not a zip");
  ManifestEntry e;
  std::string err;
  Mesh m;
  float size[3];
  REQUIRE(parse_manifest_line("x\tcar\ttrain\tf\tpkg:torcs-data\tcars/a.acc\tx,y,z\t-\tauto", 1, &e, &err));
  CHECK_FALSE(load_entry_mesh(e, d.path + "/no-cache", d.path, &m, size, &err));
  CHECK(err.find("hbeo-data fetch") != std::string::npos);
  CHECK_FALSE(load_entry_mesh(e, "", d.path, &m, size, &err));
  CHECK(err.find("--cache") != std::string::npos);
  for (const char* f : {"missing.obj", "garbage.obj", "empty.obj", "lines.obj", "fake.sh3f!a.obj"}) {
    REQUIRE(parse_manifest_line(std::string("x\tcar\ttrain\tf\tdir:.\t") + f + "\tx,y,z\t-\tauto", 1, &e, &err));
    err.clear();
    INFO(f);
    CHECK_FALSE(load_entry_mesh(e, "", d.path, &m, size, &err));
    CHECK(err.find("x: ") == 0);  // names the object
  }
}

TEST_CASE("build: a user manifest plus procedural shapes, deterministic over threads", "[build]") {
  TempDir d("hbeo_pipeline_test");
  d.file("box.obj", box_obj(4.0, 1.5, 2.0));
  d.file("bad.obj", "garbage\n");
  const std::string man = d.file("m.tsv", std::string("# user objects\n") + kHeader +
                                              "mybox\tcar\ttest\tbox\tdir:.\tbox.obj\tx,y,z\t-\t4.5,1.5,2\n");
  BuildOptions o = small_build(man, d.path + "/a.hbds");
  o.views_per_object = 5;
  o.test_views = 7;
  o.procedural_per_class = 3;
  o.views_per_procedural = 4;
  BuildReport rep;
  std::string err;
  REQUIRE(build_dataset(o, &rep, &err));
  Dataset ds;
  REQUIRE(read_dataset(o.out, &ds, &err));
  REQUIRE(ds.objects.size() == 1 + 2 * 3);
  CHECK(ds.views.size() == 7 + 2 * 3 * 4);
  CHECK(ds.objects[0].name == "mybox");
  CHECK(ds.objects[0].split == Split::kTest);
  CHECK(ds.objects[0].source == Source::kReal);
  CHECK(ds.objects[0].metric_size[0] == 4.5f);
  for (const Object& ob : ds.objects)
    if (ob.source == Source::kProcedural) CHECK(ob.split != Split::kTest);
  for (const View& v : ds.views) {
    int fg = 0;
    for (uint16_t q : v.depth) fg += q != 0;
    CHECK(fg > 50);  // the object fills its bbox-fitted crop
  }
  // Same bytes with one thread.
  o.threads = 1;
  o.out = d.path + "/b.hbds";
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(file_bytes(d.path + "/a.hbds") == file_bytes(o.out));
  // A bad mesh stops the build with its name, or is skipped on request.
  const std::string man2 = d.file("m2.tsv", std::string(kHeader) + "mybox\tcar\ttrain\tbox\tdir:.\tbox.obj\tx,y,z\t-\tauto\n" +
                                                "broken\tcar\ttrain\tb\tdir:.\tbad.obj\tx,y,z\t-\tauto\n");
  o.manifest = man2;
  o.procedural_per_class = 0;
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("broken") != std::string::npos);
  o.skip_bad = true;
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(rep.objects == 1);
  CHECK(rep.skipped == 1);
  // Missing cache for pkg: sources, bad options, nothing to build.
  o.manifest = d.file("m3.tsv", std::string(kHeader) + "t\tcar\ttrain\tt\tpkg:torcs-data\ta.acc\tx,y,z\t-\tauto\n");
  o.cache = d.path + "/no-such-cache";
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("fetch") != std::string::npos);
  BuildOptions e;
  e.out = d.path + "/e.hbds";
  e.procedural_per_class = 0;
  CHECK_FALSE(build_dataset(e, &rep, &err));
  CHECK(err.find("nothing to build") != std::string::npos);
  e.grid = 30;
  CHECK_FALSE(build_dataset(e, &rep, &err));
  CHECK(err.find("grid") != std::string::npos);
}

// --extra-manifest: its rows come after the manifest's, must name a pkg:
// source, and share the families' split check with the manifest.
TEST_CASE("build: an extra manifest's rows follow the manifest's", "[build][manifest]") {
  TempDir d("hbeo_pipeline_test");
  d.file("box.obj", box_obj(4.0, 1.5, 2.0));
  std::filesystem::create_directories(d.path + "/cache/mypkg/deep");
  d.file("cache/mypkg/deep/box.obj", box_obj(0.5, 0.9, 0.5));
  const std::string man = d.file("m.tsv", std::string(kHeader) + "mybox\tcar\ttrain\tbox\tdir:.\tbox.obj\tx,y,z\t-\tauto\n");
  const std::string extra = d.file("x.tsv", std::string("# more\n") + kHeader +
                                                "pkgchair\tchair\ttrain\tc\tpkg:mypkg\tdeep/box.obj\tx,y,z\t-\tauto\n");
  BuildOptions o = small_build(man, d.path + "/a.hbds");
  o.extra_manifest = extra;
  o.cache = d.path + "/cache";
  o.views_per_object = 3;
  o.procedural_per_class = 0;
  BuildReport rep;
  std::string err;
  REQUIRE(build_dataset(o, &rep, &err));
  Dataset ds;
  REQUIRE(read_dataset(o.out, &ds, &err));
  REQUIRE(ds.objects.size() == 2);
  CHECK(ds.objects[0].name == "mybox");
  CHECK(ds.objects[1].name == "pkgchair");
  CHECK(ds.classes[ds.objects[1].class_id] == "chair");
  // Without it, the manifest alone.
  o.extra_manifest.clear();
  o.out = d.path + "/b.hbds";
  REQUIRE(build_dataset(o, &rep, &err));
  REQUIRE(read_dataset(o.out, &ds, &err));
  CHECK(ds.objects.size() == 1);
  // A dir: row in the extra manifest is refused with its file and line.
  o.extra_manifest = d.file("y.tsv", std::string(kHeader) + "z\tcar\ttrain\tz\tdir:.\tbox.obj\tx,y,z\t-\tauto\n");
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("y.tsv:2") != std::string::npos);
  CHECK(err.find("pkg:") != std::string::npos);
  // A family on both sides of a split across the two files is refused.
  o.extra_manifest = d.file("w.tsv", std::string(kHeader) + "w\tcar\tval\tbox\tpkg:mypkg\tdeep/box.obj\tx,y,z\t-\tauto\n");
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("family 'box'") != std::string::npos);
}

// ProceduralOptions::table_long_z: the same table turned a quarter turn
// about +Y, so its long side runs along Z (as the manifest's real tables)
// instead of X; the other classes are untouched.
TEST_CASE("procedural: table_long_z turns the table's long side to Z", "[procedural]") {
  std::string err;
  ProceduralOptions z;
  z.table_long_z = true;
  int longer_z = 0, longer_x = 0;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    SplitMix a{seed}, b{seed};
    Mesh mx, mz;
    REQUIRE(generate_shape("table", &a, &mx, &err));
    REQUIRE(generate_shape("table", &b, &mz, &err, z));
    REQUIRE(mx.v.size() == mz.v.size());
    REQUIRE(mx.f == mz.f);
    for (size_t k = 0; k + 2 < mx.v.size(); k += 3) {
      REQUIRE(mz.v[k] == mx.v[k + 2]);
      REQUIRE(mz.v[k + 1] == mx.v[k + 1]);
      REQUIRE(mz.v[k + 2] == -mx.v[k]);
    }
    Aabb bx, bz;
    REQUIRE(mesh_bounds(mx, &bx, &err));
    REQUIRE(mesh_bounds(mz, &bz, &err));
    const double ex = bx.hi[0] - bx.lo[0], ez = bx.hi[2] - bx.lo[2];
    CHECK(ex >= ez - 1e-6);  // the generator's own: long (or square) along X
    longer_x += ex > ez * 1.05;
    longer_z += (bz.hi[2] - bz.lo[2]) > (bz.hi[0] - bz.lo[0]) * 1.05;
    SplitMix c{seed}, d{seed};
    Mesh sx, sz;
    REQUIRE(generate_shape("sofa", &c, &sx, &err));
    REQUIRE(generate_shape("sofa", &d, &sz, &err, z));
    REQUIRE(sx.v == sz.v);
  }
  CHECK(longer_x > 25);
  CHECK(longer_z == longer_x);
}

TEST_CASE("procedural: every generator gives valid, non-degenerate meshes", "[procedural]") {
  SplitMix rng{123};
  std::string err;
  for (int version : {1, 2})
  for (const char* cls : {"car", "airplane", "sofa", "chair", "table", "bed"}) {
    ProceduralOptions po;
    po.version = version;
    for (int i = 0; i < 1000; ++i) {
      Mesh m;
      REQUIRE(generate_shape(cls, &rng, &m, &err, po));
      REQUIRE(m.num_triangles() > 10);
      for (uint32_t f : m.f) REQUIRE(f < m.num_vertices());
      double ext[3];
      REQUIRE(normalize_canonical(&m, ext, &err));
      // Canonical frame: the longest extent is 1 and everything fits the cube.
      REQUIRE(std::max({ext[0], ext[1], ext[2]}) > 0);
      for (float c : m.v) REQUIRE(std::fabs(c) <= 0.5f + 1e-6f);
    }
  }
  Mesh m;
  CHECK_FALSE(generate_shape("teapot", &rng, &m, &err));
  CHECK(err.find("teapot") != std::string::npos);
}

TEST_CASE("fetch: an unknown package gives a clear error, not a crash", "[fetch]") {
  TempDir d("hbeo_pipeline_test");
  FetchOptions o;
  o.cache = d.path;
  o.packages = {"hbeo-no-such-package-xyz"};
  std::string err;
  CHECK_FALSE(fetch_packages(o, &err));
  CHECK(err.find("apt-get download") != std::string::npos);
  o.cache = "";
  CHECK_FALSE(fetch_packages(o, &err));
  CHECK(err.find("--cache") != std::string::npos);
  // An extracted package is skipped without touching the network.
  std::system(("mkdir -p '" + d.path + "/pkg' && touch '" + d.path + "/pkg/.hbeo-extracted'").c_str());
  o.cache = d.path;
  o.packages = {"pkg"};
  CHECK(fetch_packages(o, &err));
}

// Sensor views: the crop comes from the pinhole camera through the adapter and
// the label is the pose in the crop's virtual camera, so the object's own
// voxels rendered at the label fill the crop's silhouette (orthographic
// render, so perspective keeps the overlap below 1; a label off by the
// virtual camera's turn, or taken in the real camera, overlaps less).
TEST_CASE("render_object: sensor views carry the crop-frame pose", "[build][sensor]") {
  namespace k = hbeo::kernels;
  SplitMix g{7};
  Mesh mesh;
  std::string err;
  REQUIRE(generate_shape("car", &g, &mesh, &err));
  BuildOptions o;
  o.sensor.off_centre_fraction = 1.0;  // every view off-centre: the virtual camera turns
  ObjectResult ortho, sensor, again;
  REQUIRE(render_object(mesh, o, 11, 24, &ortho, &err));
  o.sensor_fraction = 1.0;
  REQUIRE(render_object(mesh, o, 11, 24, &sensor, &err));
  REQUIRE(render_object(mesh, o, 11, 24, &again, &err));
  REQUIRE(sensor.views.size() == 24);
  for (size_t i = 0; i < sensor.views.size(); ++i) {  // deterministic
    CHECK(sensor.views[i].depth == again.views[i].depth);
    CHECK(std::memcmp(sensor.views[i].axis_angle, again.views[i].axis_angle, 12) == 0);
  }
  const int gsz = o.grid, C = o.crop;
  std::vector<uint8_t> occ(size_t(gsz) * gsz * gsz);
  for (int z = 0; z < gsz; ++z)
    for (int y = 0; y < gsz; ++y)
      for (int x = 0; x < gsz; ++x) occ[(size_t(z) * gsz + y) * gsz + x] = sensor.object.voxel(gsz, x, y, z);
  auto grid = std::make_unique<k::VoxelGrid>();
  REQUIRE(k::voxel_grid_build_u8(occ.data(), gsz, grid.get()) == hbeo::Status::kOk);
  std::vector<uint8_t> sil(size_t(C) * C);
  auto iou = [&](const View& v, const float R[9]) {
    k::OrthoFit fit{};
    if (k::raycast_ortho_fitted(*grid, R, C, o.margin, nullptr, sil.data(), &fit) != hbeo::Status::kOk) return 0.0;
    int I = 0, U = 0;
    for (int p = 0; p < C * C; ++p) {
      const bool a = sil[p] != 0, b = v.depth[p] != 0;
      I += a && b;
      U += a || b;
    }
    return U ? double(I) / U : 0.0;
  };
  double ortho_iou = 0, sensor_iou = 0, turned_iou = 0;
  int differ = 0;
  for (size_t i = 0; i < sensor.views.size(); ++i) {
    float R[9], Ro[9], T[9], Rt[9];
    k::so3_exp(ortho.views[i].axis_angle, Ro);
    ortho_iou += iou(ortho.views[i], Ro);
    k::so3_exp(sensor.views[i].axis_angle, R);
    sensor_iou += iou(sensor.views[i], R);
    // The same label turned 20 degrees about the crop's vertical axis.
    const float r[3] = {0.0f, 0.349066f, 0.0f};
    k::so3_exp(r, T);
    k::so3_mul(T, R, Rt);
    turned_iou += iou(sensor.views[i], Rt);
    differ += ortho.views[i].depth != sensor.views[i].depth;
  }
  const double n = double(sensor.views.size());
  INFO("mean silhouette IoU: ortho " << ortho_iou / n << ", sensor " << sensor_iou / n << ", turned "
                                     << turned_iou / n);
  CHECK(differ == int(n));
  CHECK(ortho_iou / n > 0.85);
  CHECK(sensor_iou / n > 0.75);
  CHECK(sensor_iou / n > turned_iou / n + 0.02);
}

TEST_CASE("build: a sensor fraction outside [0, 1] is refused", "[build][sensor]") {
  BuildOptions o;
  o.out = "/tmp/hbeo_never_written.hbds";
  BuildReport rep;
  std::string err;
  o.sensor_fraction = 1.5;
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("sensor-fraction") != std::string::npos);
  o.sensor_fraction = -0.1;
  CHECK_FALSE(build_dataset(o, &rep, &err));
}

TEST_CASE("build: stretched copies of the real training meshes are appended, the rest unchanged",
          "[build]") {
  TempDir d("hbeo_pipeline_stretch");
  d.file("box.obj", box_obj(4.0, 1.5, 2.0));
  const std::string man =
      d.file("m.tsv", std::string(kHeader) + "trainbox\tcar\ttrain\tb1\tdir:.\tbox.obj\tx,y,z\t-\t4,1.5,2\n" +
                          "valbox\tcar\tval\tb2\tdir:.\tbox.obj\tx,y,z\t-\t4,1.5,2\n" +
                          "chairbox\tchair\ttrain\tb3\tdir:.\tbox.obj\tx,y,z\t-\t4,1.5,2\n");
  BuildOptions o = small_build(man, d.path + "/plain.hbds");
  o.views_per_object = 4;
  o.procedural_per_class = 2;
  o.views_per_procedural = 3;
  BuildReport rep;
  std::string err;
  REQUIRE(build_dataset(o, &rep, &err));
  Dataset plain;
  REQUIRE(read_dataset(o.out, &plain, &err));

  o.stretch_variants = 3;
  o.stretch_views = 5;
  o.stretch_max = 1.3;
  o.stretch_classes = {"car"};
  o.out = d.path + "/stretched.hbds";
  REQUIRE(build_dataset(o, &rep, &err));
  Dataset st;
  REQUIRE(read_dataset(o.out, &st, &err));
  // Only the car's train object is copied: not the val box, not the chair.
  REQUIRE(st.objects.size() == plain.objects.size() + 3);
  REQUIRE(st.views.size() == plain.views.size() + 3 * 5);
  for (size_t i = 0; i < plain.objects.size(); ++i) {
    CHECK(st.objects[i].name == plain.objects[i].name);
    CHECK(st.objects[i].voxels == plain.objects[i].voxels);
  }
  for (size_t i = 0; i < plain.views.size(); ++i) {
    CHECK(st.views[i].object == plain.views[i].object);
    CHECK(st.views[i].depth == plain.views[i].depth);
  }
  // The occupied voxels' extent per axis, in voxels.
  auto extent = [&](const Object& ob, int a) {
    const int g = int(st.grid);
    int lo = g, hi = -1;
    for (int z = 0; z < g; ++z)
      for (int y = 0; y < g; ++y)
        for (int x = 0; x < g; ++x)
          if (ob.voxel(g, x, y, z)) {
            const int c = a == 0 ? x : a == 1 ? y : z;
            lo = std::min(lo, c), hi = std::max(hi, c);
          }
    return double(hi - lo + 1);
  };
  const Object& base = st.objects[0];
  REQUIRE(base.name == "trainbox");
  std::vector<std::vector<uint8_t>> seen = {base.voxels};
  for (int k = 1; k <= 3; ++k) {
    const Object& v = st.objects[plain.objects.size() + size_t(k - 1)];
    CHECK(v.name == "trainbox~s" + std::to_string(k));
    CHECK(v.split == Split::kTrain);
    CHECK(v.source == Source::kReal);
    CHECK(v.class_id == base.class_id);
    double f[3];
    for (int a = 0; a < 3; ++a) {
      f[a] = double(v.metric_size[a]) / double(base.metric_size[a]);
      CHECK(f[a] >= 1 / 1.3 - 1e-6);
      CHECK(f[a] <= 1.3 + 1e-6);
    }
    // The voxels follow the stretch: the ratio of two axes' extents changes
    // by the ratio of their factors (to within the voxel rounding).
    const double want = (4.0 * f[0]) / (1.5 * f[1]);
    CHECK(extent(v, 0) / extent(v, 1) == Approx(want).epsilon(0.15));
    for (const auto& s : seen) CHECK(v.voxels != s);
    seen.push_back(v.voxels);
  }
  for (size_t i = plain.views.size(); i < st.views.size(); ++i) CHECK(st.views[i].object >= plain.objects.size());
  // Deterministic over threads.
  o.threads = 1;
  o.out = d.path + "/stretched1.hbds";
  REQUIRE(build_dataset(o, &rep, &err));
  CHECK(file_bytes(d.path + "/stretched.hbds") == file_bytes(o.out));
  o.stretch_max = 0.5;
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("stretch-max") != std::string::npos);
  o.stretch_max = 1.3;
  o.stretch_classes = {"car", "sofa"};  // sofa is not among o.classes
  CHECK_FALSE(build_dataset(o, &rep, &err));
  CHECK(err.find("'sofa'") != std::string::npos);
}
