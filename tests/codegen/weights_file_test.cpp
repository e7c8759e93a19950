// The weights file container and model checks (docs/weights-format.md):
// round trip, byte-identical output, and a clear refusal for every kind of
// damage.
#include <catch2/catch.hpp>

#include <cstring>
#include <random>

#include "weights_file.h"

using namespace hbeo::codegen;

namespace {

// A small but complete mdn model: conv 8x8 -> fc head.
ModelSpec small_spec() {
  ModelSpec m;
  m.classes = {"a", "b"};
  m.input = 8;
  m.grid = 4;
  m.shape_dim = 3;
  m.mdn_k = 2;
  LayerSpec c;
  c.kind = LayerSpec::kConv;
  c.k = 3; c.stride = 2; c.pad = 1; c.cin = 1; c.cout = 2; c.relu = true;
  LayerSpec f;
  f.kind = LayerSpec::kFc;
  f.cin = 4 * 4 * 2; f.cout = 3 + 2 + 2 * 7; f.relu = false;
  m.layers = {c, f};
  return m;
}

WeightsFile small_file(uint32_t seed) {
  ModelSpec m = small_spec();
  WeightsFile wf;
  set_model_meta(m, &wf);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  auto vec = [&](std::size_t n) {
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
  };
  wf.add_f32("layer.0.weight", {3, 3, 1, 2}, vec(18).data());
  wf.add_f32("layer.0.bias", {2}, vec(2).data());
  wf.add_f32("layer.1.weight", {32, 19}, vec(32 * 19).data());
  wf.add_f32("layer.1.bias", {19}, vec(19).data());
  std::vector<int8_t> basis(3 * 64);
  for (auto& b : basis) b = int8_t(int(rng() % 255) - 127);
  wf.add_s8("subspace.basis", {3, 64}, basis.data());
  wf.add_f32("subspace.scale", {3}, vec(3).data());
  wf.add_f32("subspace.mean", {64}, vec(64).data());
  return wf;
}

std::vector<uint8_t> bytes_of(const WeightsFile& wf) {
  std::vector<uint8_t> b;
  std::string err;
  REQUIRE(serialize_weights(wf, &b, &err));
  return b;
}

// Rewrites the trailing CRC so that a deliberate edit is seen by the model
// checks, not by the CRC check.
void fix_crc(std::vector<uint8_t>* b) {
  uint32_t c = crc32_ieee(b->data(), b->size() - 4);
  for (int i = 0; i < 4; ++i) (*b)[b->size() - 4 + i] = uint8_t(c >> (8 * i));
}

}  // namespace

TEST_CASE("crc32 matches zlib's check value") {
  const char* s = "123456789";
  CHECK(crc32_ieee(reinterpret_cast<const uint8_t*>(s), 9) == 0xCBF43926u);
}

TEST_CASE("weights file round-trips and is byte-identical") {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    WeightsFile wf = small_file(seed);
    std::vector<uint8_t> a = bytes_of(wf), b = bytes_of(small_file(seed));
    REQUIRE(a == b);
    WeightsFile back;
    std::string err;
    REQUIRE(parse_weights(a.data(), a.size(), &back, &err));
    CHECK(back.meta == wf.meta);
    REQUIRE(back.tensors.size() == wf.tensors.size());
    for (std::size_t i = 0; i < wf.tensors.size(); ++i) {
      CHECK(back.tensors[i].name == wf.tensors[i].name);
      CHECK(back.tensors[i].data == wf.tensors[i].data);
      CHECK(back.tensors[i].ndim == wf.tensors[i].ndim);
    }
    CHECK(bytes_of(back) == a);
    ModelSpec m;
    REQUIRE(parse_model(back, &m, &err));
    CHECK(m.head_outputs() == 19);
    CHECK(m.layers[1].in_c == 2);
    CHECK(m.has_mean);
  }
}

TEST_CASE("tensor data starts at multiples of 64 from a 64-aligned D") {
  std::vector<uint8_t> b = bytes_of(small_file(3));
  uint32_t meta = 0, count = 0;
  std::memcpy(&meta, &b[12], 4);
  std::memcpy(&count, &b[16], 4);
  std::size_t d = (32 + meta + count * 128 + 63) / 64 * 64;
  for (uint32_t i = 0; i < count; ++i) {
    uint64_t off = 0;
    std::memcpy(&off, &b[32 + meta + i * 128 + 88], 8);
    CHECK(off % 64 == 0);
    CHECK((d + off) % 64 == 0);
  }
}

TEST_CASE("every truncation is refused") {
  std::vector<uint8_t> b = bytes_of(small_file(4));
  WeightsFile out;
  std::string err;
  for (std::size_t n = 0; n < b.size(); n += (n < 600 ? 1 : 97)) {
    CHECK_FALSE(parse_weights(b.data(), n, &out, &err));
    CHECK(!err.empty());
  }
}

TEST_CASE("every single-byte corruption is refused") {
  std::vector<uint8_t> b = bytes_of(small_file(5));
  WeightsFile out;
  std::string err;
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    std::vector<uint8_t> c = b;
    std::size_t at = rng() % c.size();
    c[at] ^= uint8_t(1u << (rng() % 8));
    CHECK_FALSE(parse_weights(c.data(), c.size(), &out, &err));
  }
}

TEST_CASE("wrong version and magic are refused with their own message") {
  std::vector<uint8_t> b = bytes_of(small_file(6));
  WeightsFile out;
  std::string err;
  std::vector<uint8_t> v = b;
  v[8] = 2;
  fix_crc(&v);
  CHECK_FALSE(parse_weights(v.data(), v.size(), &out, &err));
  CHECK(err.find("version") != std::string::npos);
  v = b;
  v[0] = 'X';
  fix_crc(&v);
  CHECK_FALSE(parse_weights(v.data(), v.size(), &out, &err));
  CHECK(err.find("magic") != std::string::npos);
  v = b;
  v[v.size() - 1] ^= 1;
  CHECK_FALSE(parse_weights(v.data(), v.size(), &out, &err));
  CHECK(err.find("CRC") != std::string::npos);
}

TEST_CASE("inconsistent models are refused") {
  std::string err;
  ModelSpec m;
  {
    WeightsFile wf = small_file(8);
    wf.set("layer.1", "fc in=32 out=20 act=none");
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("head") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("classes", "a,b,c");
    CHECK_FALSE(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("mdn.components", "3");
    CHECK_FALSE(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("layer.0", "conv k=3 s=1 p=1 cin=1 cout=2 act=relu");
    CHECK_FALSE(parse_model(wf, &m, &err));  // fc in no longer matches
    CHECK(err.find("layer.1") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.tensors[0].shape[3] = 3;
    wf.tensors[0].data.resize(27 * 4);
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("layer.0.weight") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.tensors.erase(wf.tensors.begin() + 4);  // basis
    CHECK_FALSE(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(wf.tensors[1].data.data(), &nan, 4);
    CHECK_FALSE(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("grid", "6");
    CHECK_FALSE(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("head", "regression");
    CHECK_FALSE(parse_model(wf, &m, &err));  // head size now wrong
  }
}

TEST_CASE("pose_classes: the classes with a pose; absent, every class") {
  std::string err;
  ModelSpec m;
  {
    WeightsFile wf = small_file(8);
    REQUIRE(parse_model(wf, &m, &err));
    CHECK(m.no_pose_classes == 0u);
    CHECK(wf.get("pose_classes") == nullptr);
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("pose_classes", "b");
    REQUIRE(parse_model(wf, &m, &err));
    CHECK(m.no_pose_classes == 1u);  // class 0 ("a") has none
    // set_model_meta writes it back, byte-identical.
    WeightsFile back = small_file(8);
    set_model_meta(m, &back);
    CHECK(bytes_of(back) == bytes_of(wf));
    wf.set("pose_classes", "b,a");
    REQUIRE(parse_model(wf, &m, &err));
    CHECK(m.no_pose_classes == 0u);
  }
  for (const char* bad : {"", "c", "a,a", "a,", "A"}) {
    WeightsFile wf = small_file(8);
    wf.set("pose_classes", bad);
    INFO("pose_classes=" << bad);
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("pose_classes") != std::string::npos);
  }
}

TEST_CASE("format_float round-trips") {
  std::mt19937 rng(9);
  for (int i = 0; i < 5000; ++i) {
    uint32_t bits = rng();
    float f;
    std::memcpy(&f, &bits, 4);
    if (!std::isfinite(f)) continue;
    CHECK(std::strtof(format_float(f).c_str(), nullptr) == f);
  }
  CHECK(format_float(0.1f) == "0.1");
  CHECK(format_float(-1.0f) == "-1");
}
