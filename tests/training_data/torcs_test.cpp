// TORCS wheels from the car XML: units, the wheel geometry, clear errors, and
// load_entry_mesh adding them to an .acc body (a tiny AC3D box, no package
// cache needed).
#include <catch2/catch.hpp>

#include <fstream>

#include "manifest.h"
#include "temp_dir.h"
#include "torcs.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;

namespace {

std::string wheel_section(const char* name, double ypos, const char* ride_attr) {
  return std::string("<section name=\"") + name + "\">\n  <attnum name=\"ypos\" unit=\"m\" val=\"" +
         std::to_string(ypos) +
         "\"/>\n  <attnum name=\"rim diameter\" min=\"15\" max=\"17\" unit=\"in\" val=\"16.0\"/>\n"
         "  <attnum name=\"tire width\" unit=\"mm\" val=\"200\"/>\n"
         "  <attnum name=\"tire height-width ratio\" val=\".5\"/>\n  " +
         ride_attr + "\n</section>\n";
}

// Front axle at +1.3 m, rear at -1.2 m (the rear's unit left to the default).
std::string car_xml(const char* ride_attr = "<attnum name=\"ride height\" unit=\"mm\" val=\"100\"/>") {
  return "<?xml version=\"1.0\"?>\n<params name=\"car\">\n"
         "<section name=\"Front Axle\">\n  <attnum name=\"xpos\" unit=\"m\" val=\"1.3\"/>\n</section>\n"
         "<section name=\"Rear Axle\">\n  <attnum name=\"xpos\" val=\"-1.2\"/>\n</section>\n" +
         wheel_section("Front Right Wheel", -0.8, ride_attr) + wheel_section("Front Left Wheel", 0.8, ride_attr) +
         wheel_section("Rear Right Wheel", -0.8, ride_attr) + wheel_section("Rear Left Wheel", 0.8, ride_attr) +
         "</params>\n";
}

// A closed box x in [-2, 2], y in [0, 1.2], z in [-0.9, 0.9] as AC3D text.
std::string box_ac() {
  const double x[2] = {-2, 2}, y[2] = {0, 1.2}, z[2] = {-0.9, 0.9};
  std::string s = "AC3Db\nMATERIAL \"\" rgb 1 1 1  amb 0.2 0.2 0.2  emis 0 0 0  spec 0 0 0  shi 0  trans 0\n"
                  "OBJECT world\nkids 1\nOBJECT poly\nname \"body\"\nnumvert 8\n";
  for (int i = 0; i < 8; ++i)
    s += std::to_string(x[i & 1]) + " " + std::to_string(y[(i >> 1) & 1]) + " " + std::to_string(z[i >> 2]) + "\n";
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  s += "numsurf 6\n";
  for (const auto& f : q) {
    s += "SURF 0x10\nmat 0\nrefs 4\n";
    for (int k = 0; k < 4; ++k) s += std::to_string(f[k]) + " 0 0\n";
  }
  return s + "kids 0\n";
}

}  // namespace

TEST_CASE("torcs wheels: positions and sizes from the car XML, in metres", "[torcs]") {
  std::vector<TorcsWheel> w;
  std::string err;
  REQUIRE(parse_torcs_wheels(car_xml(), &w, &err));
  REQUIRE(w.size() == 4);
  const double r = 16 * 0.0254 / 2 + 0.2 * 0.5;  // rim radius + tyre height
  for (size_t i = 0; i < 4; ++i) {
    INFO(i);
    CHECK(w[i].x == Approx(i < 2 ? 1.3 : -1.2));
    CHECK(w[i].z == Approx(i % 2 == 0 ? -0.8 : 0.8));
    CHECK(w[i].radius == Approx(r));
    CHECK(w[i].half_width == Approx(0.1));
    CHECK(w[i].y == Approx(r - 0.1));  // stands on the ground 0.1 m under the body
  }
  // A ride height without a unit is in millimetres, TORCS's default.
  REQUIRE(parse_torcs_wheels(car_xml("<attnum name=\"ride height\" val=\"250\"/>"), &w, &err));
  CHECK(w[0].y == Approx(r - 0.25));
}

TEST_CASE("torcs wheels: missing sections, attributes and bad values are errors that name them", "[torcs]") {
  std::vector<TorcsWheel> w;
  std::string err;
  CHECK_FALSE(parse_torcs_wheels("<params/>", &w, &err));
  CHECK(err.find("Front Axle") != std::string::npos);
  std::string xml = car_xml();
  xml.replace(xml.find("Rear Left Wheel"), 15, "Rear Left Whee_");
  CHECK_FALSE(parse_torcs_wheels(xml, &w, &err));
  CHECK(err.find("Rear Left Wheel") != std::string::npos);
  CHECK_FALSE(parse_torcs_wheels(car_xml("<attnum name=\"ride heigth\" val=\"100\"/>"), &w, &err));
  CHECK(err.find("ride height") != std::string::npos);
  CHECK_FALSE(parse_torcs_wheels(car_xml("<attnum name=\"ride height\" unit=\"furlong\" val=\"1\"/>"), &w, &err));
  CHECK(err.find("furlong") != std::string::npos);
  CHECK_FALSE(parse_torcs_wheels(car_xml("<attnum name=\"ride height\" val=\"abc\"/>"), &w, &err));
  CHECK(err.find("no number") != std::string::npos);
  xml = car_xml();
  xml.replace(xml.find("val=\"200\""), 9, "val=\"-20\"");
  CHECK_FALSE(parse_torcs_wheels(xml, &w, &err));
  CHECK(err.find("non-positive") != std::string::npos);
}

TEST_CASE("mesh loading: an .acc with its XML beside it gets its wheels; without one it does not", "[torcs][manifest]") {
  TempDir d("hbeo_torcs_test");
  d.file("car.acc", box_ac());
  d.file("bare.acc", box_ac());
  d.file("car.xml", car_xml());
  ManifestEntry e;
  std::string err;
  float size[3];
  Mesh bare, car;
  REQUIRE(parse_manifest_line("b\tcar\ttrain\tf\tdir:.\tbare.acc\tx,y,z\t-\tauto", 1, &e, &err));
  REQUIRE(load_entry_mesh(e, "", d.path, &bare, size, &err));
  CHECK(size[1] == Approx(1.2));
  REQUIRE(parse_manifest_line("c\tcar\ttrain\tf\tdir:.\tcar.acc\tx,y,z\t-\tauto", 1, &e, &err));
  REQUIRE(load_entry_mesh(e, "", d.path, &car, size, &err));
  CHECK(car.num_triangles() > bare.num_triangles() + 4 * 24);
  Aabb b;
  REQUIRE(mesh_bounds(car, &b, &err));
  CHECK(b.lo[1] == Approx(-0.1).margin(1e-5));     // the tyres reach the ground under the body
  CHECK(b.hi[2] == Approx(0.9).margin(1e-5));      // the wheels (0.8 + 0.1) end at the body's side
  CHECK(b.lo[0] == Approx(-2.0).margin(1e-5));
  CHECK(size[1] == Approx(1.3).margin(1e-5));      // metric size includes the wheels
  Mesh off;
  REQUIRE(load_entry_mesh(e, "", d.path, &off, size, &err, /*torcs_wheels=*/false));
  CHECK(off.num_triangles() == bare.num_triangles());
  // A broken XML is an error naming the object and the file, not a wheel-less car.
  d.file("car.xml", "<params></params>");
  CHECK_FALSE(load_entry_mesh(e, "", d.path, &car, size, &err));
  CHECK(err.find("c: ") == 0);
  CHECK(err.find("car.xml") != std::string::npos);
}
