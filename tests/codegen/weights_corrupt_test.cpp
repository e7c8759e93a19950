// Corrupted and crafted weights files (docs/weights-format.md, "Errors"): one
// case per structural check of parse_weights, each built from a valid file
// with one field changed and the CRC recomputed afterwards, so that the check
// under test is the one that fires (not the size or CRC check) and its message
// names the field. Then the model-level rules that keep crafted names out of
// the generated C++: the tensor-name pattern, unknown tensors, class names,
// size overflow.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "codegen.h"
#include "weights_file.h"

using namespace hbeo::codegen;

namespace {

// The small mdn model of weights_file_test.cpp: conv 8x8 -> fc head, grid 4.
WeightsFile small_file(uint32_t seed, const std::string& pad_key = "") {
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
  WeightsFile wf;
  set_model_meta(m, &wf);
  wf.set("train.aa", "xy");  // patched in place by the metadata cases
  wf.set("train.bb", "xy");
  if (!pad_key.empty()) wf.set("train.pad", pad_key);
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

uint32_t rd32(const std::vector<uint8_t>& b, std::size_t at) {
  uint32_t v;
  std::memcpy(&v, &b[at], 4);
  return v;
}
uint64_t rd64(const std::vector<uint8_t>& b, std::size_t at) {
  uint64_t v;
  std::memcpy(&v, &b[at], 8);
  return v;
}
void wr32(std::vector<uint8_t>* b, std::size_t at, uint32_t v) { std::memcpy(&(*b)[at], &v, 4); }
void wr64(std::vector<uint8_t>* b, std::size_t at, uint64_t v) { std::memcpy(&(*b)[at], &v, 8); }

// The CRC over every byte before the last four, written into them.
void fix_crc(std::vector<uint8_t>* b) { wr32(b, b->size() - 4, crc32_ieee(b->data(), b->size() - 4)); }

std::size_t meta_at() { return 32; }
std::size_t meta_bytes(const std::vector<uint8_t>& b) { return rd32(b, 12); }
std::size_t entry_at(const std::vector<uint8_t>& b, std::size_t i) { return 32 + meta_bytes(b) + 128 * i; }
std::size_t data_at(const std::vector<uint8_t>& b) {
  return (entry_at(b, rd32(b, 16)) + 63) / 64 * 64;
}
void set_name(std::vector<uint8_t>* b, std::size_t i, const std::string& name) {
  const std::size_t e = entry_at(*b, i);
  std::memset(&(*b)[e], 0, 64);
  std::memcpy(&(*b)[e], name.data(), std::min<std::size_t>(name.size(), 64));
}
// Position of `text` inside the metadata block.
std::size_t meta_find(const std::vector<uint8_t>& b, const std::string& text) {
  std::string meta(reinterpret_cast<const char*>(&b[meta_at()]), meta_bytes(b));
  std::size_t p = meta.find(text);
  REQUIRE(p != std::string::npos);
  return meta_at() + p;
}

// Parses; the result must be a refusal whose message holds every `words`.
void refused(const std::vector<uint8_t>& b, const std::vector<std::string>& words) {
  WeightsFile out;
  std::string err;
  const bool ok = parse_weights(b.data(), b.size(), &out, &err);
  INFO("message: " << err);
  CHECK_FALSE(ok);
  for (const auto& w : words) CHECK(err.find(w) != std::string::npos);
}

}  // namespace

TEST_CASE("the unmodified file parses (the cases below start from it)") {
  const std::vector<uint8_t> b = bytes_of(small_file(1));
  WeightsFile out;
  std::string err;
  REQUIRE(parse_weights(b.data(), b.size(), &out, &err));
  ModelSpec m;
  REQUIRE(parse_model(out, &m, &err));
  LoadedModel lm;
  REQUIRE(load_model(out, "small", &lm, &err));
}

TEST_CASE("header fields: each check reached, CRC recomputed") {
  const std::vector<uint8_t> good = bytes_of(small_file(2));
  std::vector<uint8_t> b;
  SECTION("magic") {
    b = good;
    b[3] = 'X';
    fix_crc(&b);
    refused(b, {"'magic'"});
  }
  SECTION("version") {
    b = good;
    wr32(&b, 8, 7);
    fix_crc(&b);
    refused(b, {"'version'", "version 7"});
  }
  SECTION("reserved") {
    b = good;
    wr32(&b, 20, 1);
    fix_crc(&b);
    refused(b, {"'reserved'"});
  }
  SECTION("tensor_count above 4096") {
    b = good;
    wr32(&b, 16, 4097);
    fix_crc(&b);
    refused(b, {"'tensor_count'", "4096"});
  }
  SECTION("data_bytes above 2^40 (sum would be near 2^64)") {
    b = good;
    wr64(&b, 24, ~uint64_t(0) - 8);
    fix_crc(&b);
    refused(b, {"'data_bytes'", "2^40"});
  }
  SECTION("meta_bytes past the end") {
    b = good;
    wr32(&b, 12, 0xFFFFFFF0u);
    fix_crc(&b);
    refused(b, {"'meta_bytes'", "truncated"});
  }
  SECTION("tensor table past the end") {
    b = good;
    wr32(&b, 16, 4000);
    fix_crc(&b);
    refused(b, {"'tensor_count'", "tensor table"});
  }
  SECTION("data_bytes past the end") {
    b = good;
    wr64(&b, 24, rd64(good, 24) + 64);
    fix_crc(&b);
    refused(b, {"data_bytes", "truncated"});
  }
  SECTION("data_bytes short of the end: trailing bytes") {
    b = good;
    wr64(&b, 24, rd64(good, 24) - 4);
    fix_crc(&b);
    refused(b, {"'data_bytes'", "trailing"});
  }
  SECTION("crc") {
    b = good;
    b[data_at(b) + 5] ^= 0x40;
    refused(b, {"CRC", "'crc'"});
  }
}

TEST_CASE("metadata lines: each check reached, CRC recomputed") {
  const std::vector<uint8_t> good = bytes_of(small_file(3));
  std::vector<uint8_t> b = good;
  SECTION("control byte") {
    b[meta_find(b, "train.aa=xy") + 9] = 0x01;
    fix_crc(&b);
    refused(b, {"metadata line", "control byte 0x01"});
  }
  SECTION("NUL byte") {
    b[meta_find(b, "train.aa=xy") + 10] = 0x00;
    fix_crc(&b);
    refused(b, {"metadata line", "0x00"});
  }
  SECTION("carriage return") {
    b[meta_find(b, "train.aa=xy") + 10] = '\r';
    fix_crc(&b);
    refused(b, {"metadata line", "0x0D"});
  }
  SECTION("last line lacks its newline") {
    b[meta_at() + meta_bytes(b) - 1] = 'z';
    fix_crc(&b);
    refused(b, {"metadata", "last line"});
  }
  SECTION("line without '='") {
    b[meta_find(b, "train.aa=xy") + 8] = '_';
    fix_crc(&b);
    refused(b, {"metadata line", "key=value", "train.aa_xy"});
  }
  SECTION("empty key") {
    b[meta_find(b, "train.aa=xy")] = '=';
    fix_crc(&b);
    refused(b, {"metadata line", "key=value"});
  }
  SECTION("duplicate key") {
    const std::size_t p = meta_find(b, "train.bb=xy");
    b[p + 6] = 'a';
    b[p + 7] = 'a';
    fix_crc(&b);
    refused(b, {"duplicate key", "train.aa"});
  }
}

TEST_CASE("padding before the data: check reached, CRC recomputed") {
  // A metadata length that leaves padding between the table and D.
  std::vector<uint8_t> b;
  for (std::string pad = "x";; pad += "x") {
    b = bytes_of(small_file(4, pad));
    if (entry_at(b, rd32(b, 16)) % 64 != 0) break;
  }
  const std::size_t table_end = entry_at(b, rd32(b, 16));
  REQUIRE(table_end < data_at(b));
  b[data_at(b) - 1] = 0x20;
  fix_crc(&b);
  refused(b, {"padding", "not zero"});
}

TEST_CASE("tensor table entries: each check reached, CRC recomputed") {
  const std::vector<uint8_t> good = bytes_of(small_file(5));
  std::vector<uint8_t> b = good;
  const std::size_t e1 = entry_at(b, 1);  // layer.0.bias, f32 [2]
  SECTION("name empty") {
    set_name(&b, 1, "");
    fix_crc(&b);
    refused(b, {"tensor 1", "'name'", "empty"});
  }
  SECTION("name without NUL in 64 bytes") {
    set_name(&b, 1, std::string(64, 'a'));
    fix_crc(&b);
    refused(b, {"tensor 1", "'name'", "NUL"});
  }
  SECTION("name with bytes after its NUL") {
    b[e1 + 40] = 'q';
    fix_crc(&b);
    refused(b, {"tensor 1", "'name'", "after its NUL"});
  }
  SECTION("name injecting C++ into the generated source") {
    set_name(&b, 1, "layer.0.bias[1];}int evil;//");
    fix_crc(&b);
    refused(b, {"tensor 1", "'name'", "layer.0.bias[1];}int evil;//", "[A-Za-z_][A-Za-z0-9_.]*"});
  }
  SECTION("name with a newline, shown escaped") {
    set_name(&b, 1, "a\n#error");
    fix_crc(&b);
    refused(b, {"tensor 1", "'name'", "a\\x0A#error"});
  }
  SECTION("name starting with a digit") {
    set_name(&b, 1, "0layer");
    fix_crc(&b);
    refused(b, {"'name'", "0layer"});
  }
  SECTION("dtype") {
    wr32(&b, e1 + 64, 3);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'dtype' = 3"});
  }
  SECTION("ndim 0") {
    wr32(&b, e1 + 68, 0);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'ndim' = 0"});
  }
  SECTION("ndim 5") {
    wr32(&b, e1 + 68, 5);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'ndim' = 5"});
  }
  SECTION("zero dimension") {
    wr32(&b, e1 + 72, 0);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'shape[0]' is 0"});
  }
  SECTION("unused dimension not 1") {
    wr32(&b, e1 + 80, 2);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'shape[2]'", "unused"});
  }
  SECTION("element count whose product wraps to 0 in 64 bits") {
    // 2^20 * 2^16 * 2^28 = 2^64: a multiply checked only afterwards wraps to
    // 0 and matches nbytes = 0.
    wr32(&b, e1 + 68, 3);
    wr32(&b, e1 + 72, 1u << 20);
    wr32(&b, e1 + 76, 1u << 16);
    wr32(&b, e1 + 80, 1u << 28);
    wr64(&b, e1 + 96, 0);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'shape'", "2^36"});
  }
  SECTION("element count just above 2^36") {
    wr32(&b, e1 + 68, 2);
    wr32(&b, e1 + 72, 1u << 20);
    wr32(&b, e1 + 76, (1u << 16) + 1);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'shape'", "2^36"});
  }
  SECTION("reserved tail of the entry") {
    b[e1 + 127] = 1;
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "reserved"});
  }
  SECTION("reserved tail, first byte") {
    b[e1 + 104] = 1;
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "reserved"});
  }
  SECTION("nbytes") {
    wr64(&b, e1 + 96, 12);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'nbytes' = 12", "needs 8"});
  }
  SECTION("offset alignment") {
    wr64(&b, e1 + 88, rd64(b, e1 + 88) + 4);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'offset'", "multiple of 64"});
  }
  SECTION("offset outside the data block") {
    wr64(&b, e1 + 88, (rd64(b, 24) + 63) / 64 * 64);
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'offset'", "outside"});
  }
  SECTION("offset near 2^64 (offset + nbytes would wrap)") {
    wr64(&b, e1 + 88, ~uint64_t(63));
    fix_crc(&b);
    refused(b, {"tensor 'layer.0.bias'", "'offset'", "outside"});
  }
  SECTION("duplicate name") {
    set_name(&b, 1, "layer.0.weight");
    fix_crc(&b);
    refused(b, {"duplicate tensor 'layer.0.weight'", "'name'"});
  }
}

TEST_CASE("every single-byte corruption with the CRC recomputed is refused or harmless") {
  // With the CRC fixed up, a changed byte must either be refused (by the
  // container or the model check) or leave a file that still parses as a
  // model; it must never crash or read out of bounds (ASan builds).
  const std::vector<uint8_t> good = bytes_of(small_file(6));
  std::mt19937 rng(11);
  int refused_n = 0;
  for (std::size_t at = 0; at + 4 < good.size(); at += (at < 1400 ? 1 : 37)) {
    std::vector<uint8_t> b = good;
    b[at] ^= uint8_t(1u << (rng() % 8));
    fix_crc(&b);
    WeightsFile wf;
    ModelSpec m;
    std::string err;
    const bool ok = parse_weights(b.data(), b.size(), &wf, &err) && parse_model(wf, &m, &err);
    if (!ok) {
      ++refused_n;
      CHECK(!err.empty());
    }
  }
  CHECK(refused_n > 100);
}

TEST_CASE("tensor names: the pattern, the list of known names") {
  CHECK(valid_tensor_name("layer.0.weight"));
  CHECK(valid_tensor_name("_x"));
  CHECK(valid_tensor_name("A.b_9"));
  CHECK(valid_tensor_name(std::string(63, 'a')));
  CHECK_FALSE(valid_tensor_name(""));
  CHECK_FALSE(valid_tensor_name(std::string(64, 'a')));
  CHECK_FALSE(valid_tensor_name("9a"));
  CHECK_FALSE(valid_tensor_name(".a"));
  CHECK_FALSE(valid_tensor_name("a-b"));
  CHECK_FALSE(valid_tensor_name("a b"));
  CHECK_FALSE(valid_tensor_name("a[1]"));
  CHECK_FALSE(valid_tensor_name(std::string("a\0b", 3)));
  CHECK(known_tensor_name("layer.0.weight"));
  CHECK(known_tensor_name("layer.31.bias"));
  CHECK(known_tensor_name("subspace.basis"));
  CHECK(known_tensor_name("subspace.scale"));
  CHECK(known_tensor_name("subspace.mean"));
  CHECK(known_tensor_name("library.bits"));
  CHECK(known_tensor_name("library.class"));
  CHECK_FALSE(known_tensor_name("library.names"));
  CHECK_FALSE(known_tensor_name("layer.01.bias"));
  CHECK_FALSE(known_tensor_name("layer..bias"));
  CHECK_FALSE(known_tensor_name("layer.0.gamma"));
  CHECK_FALSE(known_tensor_name("subspace.basis2"));
}

TEST_CASE("the writer refuses what the reader would refuse") {
  std::string err;
  std::vector<uint8_t> b;
  {
    WeightsFile wf = small_file(7);
    wf.tensors[1].name = "layer.0.bias[1];}int evil;//";
    CHECK_FALSE(serialize_weights(wf, &b, &err));
    CHECK(err.find("layer.0.bias[1];}int evil;//") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(7);
    wf.tensors[1].name = "layer.0.weight";
    CHECK_FALSE(serialize_weights(wf, &b, &err));
    CHECK(err.find("duplicate tensor") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(7);
    wf.meta.emplace_back("train.aa", "again");
    CHECK_FALSE(serialize_weights(wf, &b, &err));
    CHECK(err.find("duplicate key 'train.aa'") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(7);
    wf.set("train.note", std::string("a\rb"));
    CHECK_FALSE(serialize_weights(wf, &b, &err));
    CHECK(err.find("train.note") != std::string::npos);
  }
  {
    // A shape whose element count wraps: refused before any size is used.
    WeightsFile wf = small_file(7);
    Tensor& t = wf.tensors[1];
    t.ndim = 3;
    t.shape[0] = 1u << 20;
    t.shape[1] = 1u << 16;
    t.shape[2] = 1u << 28;
    t.data.clear();
    CHECK_FALSE(serialize_weights(wf, &b, &err));
    CHECK(err.find("layer.0.bias") != std::string::npos);
    ModelSpec m;
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("layer.0.bias") != std::string::npos);
  }
}

TEST_CASE("model check: unknown tensors, crafted names, short data, class names") {
  std::string err;
  ModelSpec m;
  {
    WeightsFile wf = small_file(8);
    const float one = 1.0f;
    wf.add_f32("layer.0.gamma", {1}, &one);
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("unknown tensor 'layer.0.gamma'") != std::string::npos);
  }
  {
    // A listed name, but for a layer the graph does not have.
    WeightsFile wf = small_file(8);
    const float one = 1.0f;
    wf.add_f32("layer.2.bias", {1}, &one);
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("unknown tensor 'layer.2.bias'") != std::string::npos);
  }
  {
    // The same through a file: the container accepts the name, the model
    // check and codegen do not.
    WeightsFile wf = small_file(8);
    const float one = 1.0f;
    wf.add_f32("extra", {1}, &one);
    const std::vector<uint8_t> b = bytes_of(wf);
    WeightsFile back;
    REQUIRE(parse_weights(b.data(), b.size(), &back, &err));
    Generated g;
    CHECK_FALSE(generate_sources(back, "small", "x.hbw", &g, &err));
    CHECK(err.find("unknown tensor 'extra'") != std::string::npos);
  }
  {
    // Names built in memory bypass the parser; the model check still refuses.
    WeightsFile wf = small_file(8);
    wf.tensors[6].name = "subspace.mean[1];}int evil;//";
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("subspace.mean[1];}int evil;//") != std::string::npos);
    Generated g;
    CHECK_FALSE(generate_sources(wf, "small", "x.hbw", &g, &err));
    CHECK(err.find("subspace.mean[1];}int evil;//") != std::string::npos);
  }
  {
    // Data shorter than the shape: refused before the NaN scan reads it.
    WeightsFile wf = small_file(8);
    wf.tensors[2].data.resize(8);
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("layer.1.weight") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("classes", "a,b\",nullptr};int evil;//");
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("'classes'") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("classes", "a,b c");
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("'classes'") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("classes", "a-1,b_2");
    CHECK(parse_model(wf, &m, &err));
  }
  {
    WeightsFile wf = small_file(8);
    wf.set("layer.0", "conv k=3 s=2 p=1 cin=1 cout=5000 act=relu");
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("layer.0") != std::string::npos);
  }
}

TEST_CASE("generated C++ of a valid file: names and banner are safe") {
  WeightsFile wf = small_file(9);
  Generated g;
  std::string err;
  // A source label with a newline must not open a new line of code.
  REQUIRE(generate_sources(wf, "small", "x.hbw\n#error injected\\", &g, &err));
  CHECK(g.header.find("\n#error") == std::string::npos);
  CHECK(g.source.find("\n#error") == std::string::npos);
  CHECK(g.header.find("from x.hbw?#error injected? (CRC-32") != std::string::npos);
  for (const char* id : {"layer_0_weight", "layer_0_bias", "layer_1_weight", "layer_1_bias",
                         "subspace_basis", "subspace_scale", "subspace_mean"})
    CHECK(g.header.find(std::string(id) + "[") != std::string::npos);
  bool printable = true;
  for (char c : g.header) printable = printable && ((c >= 0x20 && c < 0x7F) || c == '\n');
  CHECK(printable);
}

namespace {

// The fuzz seeds' model: input 4, conv 3x3 s2 1->2, fc 8 -> head 10 (mdn,
// K = 1) or 6 (regression), grid 4, d = 1; about 2 KB as a file.
WeightsFile tiny_file(bool mdn, bool mean) {
  ModelSpec m;
  m.mdn = mdn;
  m.classes = {"a", "b"};
  m.input = 4;
  m.grid = 4;
  m.shape_dim = 1;
  m.mdn_k = mdn ? 1 : 0;
  LayerSpec c;
  c.kind = LayerSpec::kConv;
  c.k = 3; c.stride = 2; c.pad = 1; c.cin = 1; c.cout = 2; c.relu = true;
  LayerSpec f;
  f.kind = LayerSpec::kFc;
  f.cin = 2 * 2 * 2; f.cout = m.head_outputs(); f.relu = false;
  m.layers = {c, f};
  WeightsFile wf;
  set_model_meta(m, &wf);
  wf.set("train.note", "fuzz seed");
  std::mt19937 rng(mdn ? 21 : 22);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  auto vec = [&](std::size_t n) {
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
  };
  wf.add_f32("layer.0.weight", {3, 3, 1, 2}, vec(18).data());
  wf.add_f32("layer.0.bias", {2}, vec(2).data());
  wf.add_f32("layer.1.weight", {8, uint32_t(f.cout)}, vec(8 * std::size_t(f.cout)).data());
  wf.add_f32("layer.1.bias", {uint32_t(f.cout)}, vec(std::size_t(f.cout)).data());
  std::vector<int8_t> basis(64);
  for (auto& b : basis) b = int8_t(int(rng() % 255) - 127);
  wf.add_s8("subspace.basis", {1, 64}, basis.data());
  wf.add_f32("subspace.scale", {1}, vec(1).data());
  if (mean) wf.add_f32("subspace.mean", {64}, vec(64).data());
  return wf;
}

// name -> bytes of every seed file.
std::vector<std::pair<std::string, std::vector<uint8_t>>> fuzz_seeds() {
  std::vector<std::pair<std::string, std::vector<uint8_t>>> s;
  const std::vector<uint8_t> tiny = bytes_of(tiny_file(true, false));
  s.emplace_back("tiny_mdn.hbw", tiny);
  s.emplace_back("tiny_regression_mean.hbw", bytes_of(tiny_file(false, true)));
  {
    std::vector<uint8_t> b = tiny;  // crafted name, CRC recomputed
    set_name(&b, 1, "layer.0.bias[1];}int evil;//");
    fix_crc(&b);
    s.emplace_back("bad_name.hbw", b);
  }
  {
    WeightsFile wf = tiny_file(true, false);  // parses, refused by the model check
    const float one = 1.0f;
    wf.add_f32("layer.0.gamma", {1}, &one);
    s.emplace_back("unknown_tensor.hbw", bytes_of(wf));
  }
  {
    std::vector<uint8_t> b = tiny;  // shape product wraps to 0
    const std::size_t e = entry_at(b, 1);
    wr32(&b, e + 68, 3);
    wr32(&b, e + 72, 1u << 20);
    wr32(&b, e + 76, 1u << 16);
    wr32(&b, e + 80, 1u << 28);
    wr64(&b, e + 96, 0);
    fix_crc(&b);
    s.emplace_back("shape_overflow.hbw", b);
  }
  return s;
}

}  // namespace

TEST_CASE("fuzz seed corpus: the writer's output, parsed and refused as meant") {
  // HBEO_WRITE_FUZZ_CORPUS=1 rewrites the seeds; otherwise the committed
  // ones must be what the writer gives today.
  const std::string dir = std::string(HBEO_SOURCE_DIR) + "/tests/fuzz/corpus/weights";
  const bool write = std::getenv("HBEO_WRITE_FUZZ_CORPUS") != nullptr;
  for (const auto& [name, bytes] : fuzz_seeds()) {
    INFO(name);
    const std::string path = dir + "/" + name;
    if (write) {
      std::FILE* f = std::fopen(path.c_str(), "wb");
      REQUIRE(f);
      REQUIRE(std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size());
      std::fclose(f);
    }
    std::vector<uint8_t> disk;
    if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
      int ch;
      while ((ch = std::fgetc(f)) != EOF) disk.push_back(uint8_t(ch));
      std::fclose(f);
    }
    const bool same = disk == bytes;
    CHECK(same);
  }
  std::string err;
  for (bool mdn : {true, false}) {
    Generated g;
    REQUIRE(generate_sources(tiny_file(mdn, !mdn), "tiny", "tiny.hbw", &g, &err));
  }
  WeightsFile wf;
  const auto seeds = fuzz_seeds();
  CHECK_FALSE(parse_weights(seeds[2].second.data(), seeds[2].second.size(), &wf, &err));
  REQUIRE(parse_weights(seeds[3].second.data(), seeds[3].second.size(), &wf, &err));
  ModelSpec m;
  CHECK_FALSE(parse_model(wf, &m, &err));
  CHECK_FALSE(parse_weights(seeds[4].second.data(), seeds[4].second.size(), &wf, &err));
}

TEST_CASE("shape library tensors: parsed, generated, refused when inconsistent", "[library]") {
  // grid 4: 64 voxels, 8 bytes per exemplar; classes a, b.
  auto with_library = [](uint32_t count, uint32_t bytes, std::vector<int8_t> cls) {
    WeightsFile wf = small_file(10);
    std::vector<int8_t> bits(std::size_t(count) * bytes);
    for (std::size_t i = 0; i < bits.size(); ++i) bits[i] = int8_t(0x81 + i);
    wf.add_s8("library.bits", {count, bytes}, bits.data());
    wf.add_s8("library.class", {uint32_t(cls.size())}, cls.data());
    return wf;
  };
  std::string err;
  ModelSpec m;
  {
    WeightsFile wf = with_library(3, 8, {0, 1, 1});
    REQUIRE(parse_model(wf, &m, &err));
    CHECK(m.library_count == 3);
    auto lm = std::make_unique<LoadedModel>();
    REQUIRE(load_model(wf, "small", lm.get(), &err));
    REQUIRE(lm->desc.library != nullptr);
    CHECK(lm->desc.library->count == 3);
    CHECK(lm->desc.library->grid == 4);
    CHECK(lm->desc.library->classes[2] == 1);
    CHECK(lm->desc.library->bits[0] == 0x81);  // the bytes, read as unsigned
    Generated g;
    REQUIRE(generate_sources(wf, "small", "x.hbw", &g, &err));
    CHECK(g.header.find("const uint8_t library_bits[24]") != std::string::npos);
    CHECK(g.header.find("const uint8_t library_class[3]") != std::string::npos);
    CHECK(g.header.find("kLibrary = {4, 3, library_class, library_bits}") != std::string::npos);
    CHECK(g.header.find("&kLibrary,  // shape library") != std::string::npos);
    CHECK(g.source.find("const uint8_t library_bits[24] = {\n129,130,") != std::string::npos);
  }
  {
    // Without one: a null library in the descriptor.
    WeightsFile wf = small_file(10);
    Generated g;
    REQUIRE(generate_sources(wf, "small", "x.hbw", &g, &err));
    CHECK(g.header.find("nullptr,  // shape library") != std::string::npos);
    CHECK(g.header.find("kLibrary") == std::string::npos);
  }
  {
    WeightsFile wf = with_library(2, 8, {0, 2});  // class 2 of a two-class model
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("library.class") != std::string::npos);
  }
  {
    WeightsFile wf = with_library(2, 8, {0, -1});
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("library.class") != std::string::npos);
  }
  {
    WeightsFile wf = with_library(2, 7, {0, 1});  // 7 bytes cannot hold 64 voxels
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("library.bits") != std::string::npos);
  }
  {
    WeightsFile wf = with_library(3, 8, {0, 1});  // 3 grids, 2 classes
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("library.bits") != std::string::npos);
  }
  {
    WeightsFile wf = small_file(10);
    const int8_t c = 0;
    wf.add_s8("library.class", {1}, &c);  // without library.bits
    CHECK_FALSE(parse_model(wf, &m, &err));
    CHECK(err.find("come together") != std::string::npos);
  }
}
