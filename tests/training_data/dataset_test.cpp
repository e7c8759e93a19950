// Dataset file format (training/data/dataset.h): round trip, streaming writer
// equals the one-shot writer, and every truncation or corruption is rejected
// with an error that names the file.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

#include "dataset.h"

using namespace hbeo::data;

namespace {

std::string temp_path(const std::string& stem) {
  return "/tmp/hbeo_dataset_test_" + std::to_string(::getpid()) + "_" + stem;
}

Dataset random_dataset(std::mt19937& rng, uint32_t crop, uint32_t grid, int no, int nv) {
  Dataset d;
  d.crop = crop;
  d.grid = grid;
  d.seed = rng();
  d.adapter_margin = 0.125f;
  d.classes = {"car", "airplane", "a-class-name-of-exactly-31-char"};
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < no; ++i) {
    Object o;
    o.name = "object-" + std::to_string(i) + std::string(size_t(i % 3) * 20, 'x');
    o.class_id = uint32_t(i % 3);
    o.split = Split(i % 3);
    o.source = Source(i % 2);
    for (float& m : o.metric_size) m = float(rng() % 1000) / 100.0f;
    o.voxels.resize((size_t(grid) * grid * grid + 7) / 8);
    for (auto& b : o.voxels) b = uint8_t(byte(rng));
    d.objects.push_back(o);
  }
  for (int i = 0; i < nv; ++i) {
    View v;
    v.object = uint32_t(rng() % uint32_t(no));
    for (float& a : v.axis_angle) a = float(int(rng() % 2000) - 1000) / 400.0f;
    v.depth.resize(size_t(crop) * crop);
    for (auto& q : v.depth) q = uint16_t(rng());
    d.views.push_back(v);
  }
  return d;
}

std::vector<uint8_t> slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void spit(const std::string& p, const std::vector<uint8_t>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

}  // namespace

TEST_CASE("dataset: write/read round trip keeps every field", "[dataset]") {
  std::mt19937 rng(7);
  const std::string p = temp_path("rt.hbds");
  for (int trial = 0; trial < 20; ++trial) {
    const uint32_t crop = 8 + uint32_t(rng() % 57), grid = 4 * (1 + uint32_t(rng() % 8));
    const Dataset d = random_dataset(rng, crop, grid, 1 + int(rng() % 7), int(rng() % 30));
    std::string err;
    REQUIRE(write_dataset(p, d, &err));
    Dataset r;
    REQUIRE(read_dataset(p, &r, &err));
    CHECK(r.crop == d.crop);
    CHECK(r.grid == d.grid);
    CHECK(r.seed == d.seed);
    CHECK(r.adapter_margin == d.adapter_margin);
    CHECK(r.adapter_background == d.adapter_background);
    CHECK(r.classes == d.classes);
    REQUIRE(r.objects.size() == d.objects.size());
    for (size_t i = 0; i < d.objects.size(); ++i) {
      CHECK(r.objects[i].name == d.objects[i].name);
      CHECK(r.objects[i].class_id == d.objects[i].class_id);
      CHECK(r.objects[i].split == d.objects[i].split);
      CHECK(r.objects[i].source == d.objects[i].source);
      for (int k = 0; k < 3; ++k) CHECK(r.objects[i].metric_size[k] == d.objects[i].metric_size[k]);
      CHECK(r.objects[i].voxels == d.objects[i].voxels);
    }
    REQUIRE(r.views.size() == d.views.size());
    for (size_t i = 0; i < d.views.size(); ++i) {
      CHECK(r.views[i].object == d.views[i].object);
      for (int k = 0; k < 3; ++k) CHECK(r.views[i].axis_angle[k] == d.views[i].axis_angle[k]);
      CHECK(r.views[i].depth == d.views[i].depth);
    }
    // Size is exactly what the format says.
    const size_t expect = 8 + 24 + 8 + 8 + 32 * d.classes.size() + d.objects.size() * object_record_bytes(grid) +
                          d.views.size() * view_record_bytes(crop) + 8;
    CHECK(slurp(p).size() == expect);
  }
  std::remove(p.c_str());
}

TEST_CASE("dataset: voxel bit layout is x + g*(y + g*z), LSB first", "[dataset]") {
  Object o;
  const int g = 4;
  o.voxels.assign(8, 0);
  o.voxels[(1 + g * (2 + g * 3)) >> 3] |= uint8_t(1u << ((1 + g * (2 + g * 3)) & 7));
  int n = 0;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) n += o.voxel(g, x, y, z);
  CHECK(n == 1);
  CHECK(o.voxel(g, 1, 2, 3));
}

TEST_CASE("dataset: streaming writer gives the same bytes as write_dataset", "[dataset]") {
  std::mt19937 rng(11);
  const Dataset d = random_dataset(rng, 16, 8, 3, 12);
  const std::string a = temp_path("a.hbds"), b = temp_path("b.hbds");
  std::string err;
  REQUIRE(write_dataset(a, d, &err));
  DatasetWriter w;
  REQUIRE(w.open(b, d, uint32_t(d.views.size()), &err));
  for (const auto& v : d.views) REQUIRE(w.add_view(v, &err));
  REQUIRE(w.close(&err));
  CHECK(slurp(a) == slurp(b));
  // Announced count must match.
  DatasetWriter w2;
  REQUIRE(w2.open(b, d, uint32_t(d.views.size()) + 1, &err));
  for (const auto& v : d.views) REQUIRE(w2.add_view(v, &err));
  CHECK_FALSE(w2.close(&err));
  CHECK(err.find("announced") != std::string::npos);
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST_CASE("dataset: truncated, corrupted and foreign files are rejected", "[dataset]") {
  std::mt19937 rng(5);
  const Dataset d = random_dataset(rng, 8, 4, 2, 5);
  const std::string p = temp_path("c.hbds"), q = temp_path("d.hbds");
  std::string err;
  REQUIRE(write_dataset(p, d, &err));
  const auto good = slurp(p);
  Dataset r;
  // Every truncation length.
  for (size_t n = 0; n < good.size(); ++n) {
    spit(q, std::vector<uint8_t>(good.begin(), good.begin() + long(n)));
    err.clear();
    REQUIRE_FALSE(read_dataset(q, &r, &err));
    REQUIRE(err.find(q) != std::string::npos);
  }
  // Every single-byte corruption (header fields, records or checksum).
  for (size_t i = 0; i < good.size(); ++i) {
    auto bad = good;
    bad[i] ^= uint8_t(1u << (i % 8));
    spit(q, bad);
    err.clear();
    REQUIRE_FALSE(read_dataset(q, &r, &err));
    REQUIRE_FALSE(err.empty());
  }
  // Trailing garbage.
  auto longer = good;
  longer.push_back(0);
  spit(q, longer);
  CHECK_FALSE(read_dataset(q, &r, &err));
  CHECK(err.find("trailing") != std::string::npos);
  // Magic and version.
  auto magic = good;
  magic[0] = 'X';
  spit(q, magic);
  CHECK_FALSE(read_dataset(q, &r, &err));
  CHECK(err.find("magic") != std::string::npos);
  auto ver = good;
  ver[8] = 2;
  spit(q, ver);
  CHECK_FALSE(read_dataset(q, &r, &err));
  CHECK(err.find("version") != std::string::npos);
  // Missing file.
  CHECK_FALSE(read_dataset(temp_path("missing.hbds"), &r, &err));
  CHECK(err.find("cannot open") != std::string::npos);
  // Unwritable path.
  CHECK_FALSE(write_dataset("/nonexistent-dir/x.hbds", d, &err));
  CHECK(err.find("cannot open") != std::string::npos);
  // A bad object is refused before anything is written.
  Dataset bad = d;
  bad.objects[0].voxels.pop_back();
  CHECK_FALSE(write_dataset(q, bad, &err));
  bad = d;
  bad.views[0].object = 99;
  CHECK_FALSE(write_dataset(q, bad, &err));
  std::remove(p.c_str());
  std::remove(q.c_str());
}

TEST_CASE("dataset: depth encoding matches the format and keeps masked pixels nonzero", "[dataset]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.9999f, 2.9f);
  CHECK(encode_depth(-1.0f) == 0);
  CHECK(encode_depth(-2.0f) == 0);
  CHECK(encode_depth(NAN) == 0);
  CHECK(encode_depth(0.0f) == 16384);
  CHECK(encode_depth(1.0f) == 32768);
  CHECK(encode_depth(100.0f) == 65535);
  for (int i = 0; i < 100000; ++i) {
    const float x = u(rng);
    const uint16_t q = encode_depth(x);
    REQUIRE(q != 0);
    const double expect = std::floor((double(x) + 1.0) * 16384.0 + 0.5);
    if (expect >= 1.0 && expect <= 65535.0) REQUIRE(q == uint16_t(expect));
    REQUIRE(std::fabs(decode_depth(q) - x) <= 0.5f / 16384.0f + 1e-6f);
  }
}

TEST_CASE("select_classes keeps a selection's objects and views, renumbered", "[dataset]") {
  Dataset ds;
  ds.classes = {"car", "chair", "table"};
  for (uint32_t c : {2u, 0u, 1u, 2u, 1u}) {
    Object o;
    o.name = "o" + std::to_string(ds.objects.size());
    o.class_id = c;
    ds.objects.push_back(o);
  }
  for (uint32_t i = 0; i < 10; ++i) {
    View v;
    v.object = i % 5;
    v.axis_angle[0] = float(i);
    ds.views.push_back(v);
  }
  std::string err;
  Dataset a = ds;
  REQUIRE(select_classes(&a, {"chair", "car"}, &err));
  CHECK(a.classes == std::vector<std::string>{"chair", "car"});
  REQUIRE(a.objects.size() == 3);
  CHECK(a.objects[0].name == "o1");
  CHECK(a.objects[0].class_id == 1);  // car
  CHECK(a.objects[1].name == "o2");
  CHECK(a.objects[1].class_id == 0);  // chair
  CHECK(a.objects[2].name == "o4");
  REQUIRE(a.views.size() == 6);
  for (const auto& v : a.views) {
    const int i = int(v.axis_angle[0]);
    REQUIRE(v.object < a.objects.size());
    CHECK(a.objects[v.object].name == "o" + std::to_string(i % 5));
  }
  Dataset b = ds;
  CHECK_FALSE(select_classes(&b, {"boat"}, &err));
  CHECK(err.find("'boat'") != std::string::npos);
  CHECK(err.find("car, chair, table") != std::string::npos);
  CHECK_FALSE(select_classes(&b, {"car", "car"}, &err));
  CHECK(err.find("twice") != std::string::npos);
  CHECK_FALSE(select_classes(&b, {}, &err));
  CHECK(b.views.size() == 10);
}
