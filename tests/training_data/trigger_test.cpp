// Trigger Rally vehicles: the .vehicle XML parsed (clear errors for what is
// missing or malformed), and a vehicle in a zip loaded as body + wheels in
// the right place, directly and through a manifest row (a tiny zip written
// by the test, no package cache needed).
#include <catch2/catch.hpp>

#include <zip.h>

#include <filesystem>

#include "manifest.h"
#include "procedural.h"
#include "box_obj.h"
#include "temp_dir.h"
#include "trigger.h"

using namespace hbeo::data;
using hbeo::data::testing::TempDir;
using hbeo::data::testing::box_obj;

namespace {

std::string vehicle_xml(const std::string& part_extra = "", const std::string& wheels = "") {
  const std::string w = wheels.empty()
                            ? "    <wheel drive=\"1.0\" pos=\"0.6, 1.2, -0.2\" radius=\"0.3\" />\n"
                              "    <wheel drive=\"1.0\" pos=\"-0.6, 1.2, -0.2\" radius=\"0.3\" />\n"
                              "    <wheel drive=\"0.0\" pos=\"0.6, -1.1, -0.2\" radius=\"0.3\" />\n"
                              "    <wheel drive=\"0.0\" pos=\"-0.6, -1.1, -0.2\" radius=\"0.3\" />\n"
                            : wheels;
  return "<?xml version=\"1.0\" ?>\n<vehicle name=\"T\" type=\"car\">\n"
         "  <genparams mass=\"1000\" wheelmodel=\"t_wheel.obj\" wheelscale=\"0.033\" />\n"
         "  <!-- a <wheel> in a comment before the part is not one -->\n"
         "  <part name=\"body\" pos=\"0.0, 0.1, 0.2\" " + part_extra +
         " model=\"t.obj\" scale=\"0.01\">\n" + w +
         "    <clip type=\"body\" pos=\"1.0, 1.5, 1.0\" />\n  </part>\n</vehicle>\n";
}


void write_zip(const std::string& path, const std::vector<std::pair<std::string, std::string>>& entries) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  REQUIRE(z);
  for (const auto& e : entries) {
    zip_source_t* s = zip_source_buffer(z, e.second.data(), e.second.size(), 0);
    REQUIRE(s);
    REQUIRE(zip_file_add(z, e.first.c_str(), s, ZIP_FL_OVERWRITE) >= 0);
  }
  REQUIRE(zip_close(z) == 0);  // copies the buffers before they go out of scope
}

}  // namespace

TEST_CASE("trigger: the .vehicle XML gives body, scale, position and wheels", "[trigger]") {
  TriggerVehicle v;
  std::string err;
  REQUIRE(parse_trigger_vehicle(vehicle_xml("orientation=\"1.0, 0.0, 0.0, 0.0\""), &v, &err));
  CHECK(v.model == "t.obj");
  CHECK(v.wheel_model == "t_wheel.obj");
  CHECK(v.scale == 0.01);
  CHECK(v.part_pos[1] == 0.1);
  CHECK(v.part_pos[2] == 0.2);
  REQUIRE(v.wheels.size() == 4);
  CHECK(v.wheels[1].pos[0] == -0.6);
  CHECK(v.wheels[2].pos[1] == -1.1);
  CHECK(v.wheels[3].radius == 0.3);

  // Attributes on lines of their own, as the package's files have them.
  std::string lines = vehicle_xml();
  lines.replace(lines.find(" wheelmodel="), 1, "\n\t\t");
  lines.replace(lines.find(" model="), 1, "\n\t");
  REQUIRE(parse_trigger_vehicle(lines, &v, &err));
  CHECK(v.wheel_model == "t_wheel.obj");
  CHECK(v.model == "t.obj");
  std::string zero_scale = vehicle_xml();
  const std::string body_scale = " scale=\"0.01\"";
  zero_scale.replace(zero_scale.find(body_scale), body_scale.size(), " scale=\"0\"");
  struct Bad {
    std::string xml, says;
  };
  const Bad bad[] = {
      {"<vehicle><part pos=\"0,0,0\" model=\"a.obj\" scale=\"1\"></part></vehicle>", "genparams"},
      {vehicle_xml("orientation=\"0.7, 0.7, 0.0, 0.0\""), "orientation"},
      {vehicle_xml("", "    <wheel pos=\"0.6, 1.2\" radius=\"0.3\" />\n"), "pos=\"0.6, 1.2\""},
      {vehicle_xml("", "    <wheel pos=\"0.6, 1.2, 0\" radius=\"-1\" />\n"), "radius"},
      {vehicle_xml("", "    <wheel pos=\"0.6, 1.2, 0\" />\n"), "radius"},
      {vehicle_xml("", " "), "no <wheel>"},
      {"<vehicle><genparams wheelmodel=\"w.obj\" wheelscale=\"1\" /></vehicle>", "no <part>"},
      {zero_scale, "scale must be positive"},
      {"<vehicle><genparams wheelscale=\"1\" /><part pos=\"0,0,0\" model=\"a.obj\" scale=\"1\"></part></vehicle>",
       "wheelmodel"},
  };
  for (const auto& b : bad) {
    INFO(b.xml);
    err.clear();
    CHECK_FALSE(parse_trigger_vehicle(b.xml, &v, &err));
    CHECK(err.find(b.says) != std::string::npos);
  }
}

TEST_CASE("trigger: a vehicle in a zip loads as its body plus four wheels", "[trigger][manifest]") {
  TempDir d("hbeo_trigger_test");
  std::filesystem::create_directories(d.path + "/pkg/trig");
  const std::string zip = d.path + "/pkg/trig/data.zip";
  // Body 160 x 360 x 80 units at scale 0.01: 1.6 x 3.6 x 0.8 m, centred at
  // the part's pos (0, 0.1, 0.2). Wheel mesh 30 wide, 60 across: half as wide
  // as its diameter.
  write_zip(zip, {{"vehicles/t/t.vehicle", vehicle_xml()},
                  {"vehicles/t/t.obj", box_obj(160, 360, 80)},
                  {"vehicles/t/t_wheel.obj", box_obj(30, 60, 60)}});
  Mesh m;
  std::string err;
  REQUIRE(load_trigger_vehicle(zip, "vehicles/t/t.vehicle", &m, &err));
  Aabb b;
  REQUIRE(mesh_bounds(m, &b, &err));
  // x: the body's +-0.8 (the wheels, 0.6 +- 0.15, stay inside).
  CHECK(b.lo[0] == Approx(-0.8).margin(1e-5));
  CHECK(b.hi[0] == Approx(0.8).margin(1e-5));
  // y: the body's 0.1 +- 1.8.
  CHECK(b.lo[1] == Approx(-1.7).margin(1e-5));
  CHECK(b.hi[1] == Approx(1.9).margin(1e-5));
  // z: the wheels reach below the body's -0.2: 0.2 - 0.2 - 0.3 = -0.3 (a
  // 24-sided cylinder: within 0.3 (1 - cos 7.5 deg)); top 0.2 + 0.4.
  CHECK(b.lo[2] == Approx(-0.3).margin(0.003));
  CHECK(b.hi[2] == Approx(0.6).margin(1e-5));
  CHECK(m.num_triangles() > 12 + 4 * 24);

  // Through a manifest row: axis y,z,x turns it to the canonical frame
  // (front +X, up +Y), sizes in metres.
  ManifestEntry e;
  REQUIRE(parse_manifest_line("t\tcar\ttrain\tt\tpkg:trig\tdata.zip!vehicles/t/t.vehicle\ty,z,x\t-\tauto", 1, &e,
                              &err));
  float size[3];
  REQUIRE(load_entry_mesh(e, d.path + "/pkg", d.path, &m, size, &err));
  CHECK(size[0] == Approx(3.6f).margin(1e-4));
  CHECK(size[1] == Approx(0.9f).margin(0.003));
  CHECK(size[2] == Approx(1.6f).margin(1e-4));
  // Missing parts are errors naming them.
  write_zip(zip, {{"vehicles/t/t.vehicle", vehicle_xml()}, {"vehicles/t/t.obj", box_obj(160, 360, 80)}});
  CHECK_FALSE(load_trigger_vehicle(zip, "vehicles/t/t.vehicle", &m, &err));
  CHECK(err.find("t_wheel.obj") != std::string::npos);
  CHECK_FALSE(load_trigger_vehicle(zip, "vehicles/t/none.vehicle", &m, &err));
  CHECK(err.find("none.vehicle") != std::string::npos);
}
