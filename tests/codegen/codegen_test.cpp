// hbeo-codegen: the generated default model matches its weights file field
// by field, output is byte-identical for the same input, and the tool refuses
// damaged or inconsistent files with a message and a non-zero exit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "codegen.h"
#include "default_model.h"
#include "hbeo/estimator.h"
#include "weights_file.h"

using namespace hbeo::codegen;
namespace model = hbeo::models::default_model;

namespace {

WeightsFile default_file() {
  WeightsFile wf;
  std::string err;
  REQUIRE(read_weights(HBEO_DEFAULT_MODEL_HBW, &wf, &err));
  return wf;
}

std::vector<uint8_t> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

void fix_crc(std::vector<uint8_t>* b) {
  uint32_t c = crc32_ieee(b->data(), b->size() - 4);
  for (int i = 0; i < 4; ++i) (*b)[b->size() - 4 + i] = uint8_t(c >> (8 * i));
}

}  // namespace

TEST_CASE("generated descriptor equals the weights file it came from") {
  LoadedModel lm;
  std::string err;
  REQUIRE(load_model(default_file(), "default", &lm, &err));
  const hbeo::ModelDesc& a = model::kModel;
  const hbeo::ModelDesc& b = lm.desc;
  CHECK(a.magic == hbeo::kModelMagic);
  CHECK(std::string(a.name) == "default");
  REQUIRE(a.n_layers == b.n_layers);
  CHECK(a.input == b.input);
  CHECK(a.adapter_margin == b.adapter_margin);
  CHECK(a.adapter_background == b.adapter_background);
  REQUIRE(a.n_classes == b.n_classes);
  for (int i = 0; i < a.n_classes; ++i) CHECK(std::string(a.class_names[i]) == b.class_names[i]);
  CHECK(a.grid == b.grid);
  CHECK(a.shape_dim == b.shape_dim);
  CHECK(a.shape_threshold == b.shape_threshold);
  CHECK(a.head == b.head);
  CHECK(a.mdn_k == b.mdn_k);
  CHECK(a.mdn_var_eps == b.mdn_var_eps);
  CHECK(a.weights_crc == b.weights_crc);
  CHECK(a.no_pose_classes == b.no_pose_classes);
  for (int i = 0; i < a.n_layers; ++i) {
    const hbeo::LayerDesc &x = a.layers[i], &y = b.layers[i];
    INFO("layer " << i);
    CHECK(x.kind == y.kind);
    CHECK(x.act == y.act);
    CHECK(x.kernel == y.kernel);
    CHECK(x.stride == y.stride);
    CHECK(x.pad == y.pad);
    CHECK(x.in_h == y.in_h);
    CHECK(x.in_w == y.in_w);
    CHECK(x.in_c == y.in_c);
    CHECK(x.out_h == y.out_h);
    CHECK(x.out_w == y.out_w);
    CHECK(x.out_c == y.out_c);
    std::size_t nw = x.kind == hbeo::LayerKind::kConv
                         ? std::size_t(x.kernel) * x.kernel * x.in_c * x.out_c
                         : std::size_t(x.in_c) * x.out_c;
    CHECK(std::memcmp(x.weight, y.weight, nw * 4) == 0);
    CHECK(std::memcmp(x.bias, y.bias, std::size_t(x.out_c) * 4) == 0);
    CHECK(reinterpret_cast<std::uintptr_t>(x.weight) % 64 == 0);
  }
  const std::size_t nvox = std::size_t(a.grid) * a.grid * a.grid;
  CHECK(std::memcmp(a.basis, b.basis, nvox * std::size_t(a.shape_dim)) == 0);
  CHECK(std::memcmp(a.basis_scale, b.basis_scale, std::size_t(a.shape_dim) * 4) == 0);
  // The mean is optional (trained models keep it inside the span of W).
  REQUIRE((a.shape_mean == nullptr) == (b.shape_mean == nullptr));
  if (a.shape_mean != nullptr) CHECK(std::memcmp(a.shape_mean, b.shape_mean, nvox * 4) == 0);
  CHECK(reinterpret_cast<std::uintptr_t>(a.basis) % 64 == 0);
  CHECK(model::kArenaBytes == hbeo::arena_bytes(a));
  CHECK(model::kArenaBytes == hbeo::arena_bytes(b));
  const char* why = nullptr;
  CHECK(hbeo::validate_model(&a, &why) == hbeo::Status::kOk);
}

TEST_CASE("the descriptor is a constant expression") {
  static_assert(model::kModel.n_layers == 7, "default network has 7 layers");
  static_assert(hbeo::model_head_outputs(model::kModel) ==
                    model::kModel.shape_dim + model::kModel.n_classes + 7 * model::kModel.mdn_k,
                "head layout");
  static_assert(model::kLayers[6].out_c == hbeo::model_head_outputs(model::kModel), "head size");
  static_assert(model::kArenaBytes > 0, "arena size");
  CHECK(model::kArenaBytes == hbeo::arena_bytes(model::kModel));
}

TEST_CASE("codegen output is byte-identical and deterministic") {
  WeightsFile wf = default_file();
  Generated a, b;
  std::string err;
  REQUIRE(generate_sources(wf, "default", "default.hbw", &a, &err));
  REQUIRE(generate_sources(default_file(), "default", "default.hbw", &b, &err));
  CHECK(a.header == b.header);
  CHECK(a.source == b.source);
  CHECK(a.arena_bytes == model::kArenaBytes);
  // The random stand-in model is reproducible (compared as one bool: Catch
  // would print megabytes on a mismatch).
  std::vector<uint8_t> x, y;
  REQUIRE(serialize_weights(make_random_model({}), &x, &err));
  REQUIRE(serialize_weights(make_random_model({}), &y, &err));
  const bool same = x == y;
  CHECK(same);
  CHECK_FALSE(generate_sources(wf, "Default", "x", &a, &err));
  CHECK_FALSE(generate_sources(wf, "9x", "x", &a, &err));
}

TEST_CASE("random model: orthonormal basis, a solid mean blob") {
  WeightsFile wf = make_random_model({});
  ModelSpec spec;
  std::string err;
  REQUIRE(parse_model(wf, &spec, &err));
  CHECK(spec.classes == std::vector<std::string>({"car", "airplane", "sofa", "chair"}));
  const Tensor* basis = wf.find("subspace.basis");
  const Tensor* scale = wf.find("subspace.scale");
  const Tensor* mean = wf.find("subspace.mean");
  REQUIRE((basis && scale && mean));
  const std::size_t nv = mean->numel();
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j <= i; ++j) {
      double dot = 0;
      for (std::size_t v = 0; v < nv; ++v)
        dot += double(basis->s8()[i * nv + v]) * scale->f32()[i] * double(basis->s8()[j * nv + v]) * scale->f32()[j];
      CHECK(dot == Approx(i == j ? 1.0 : 0.0).margin(0.01));
    }
  std::size_t inside = 0;
  for (std::size_t v = 0; v < nv; ++v) inside += mean->f32()[v] > 0.5f;
  CHECK(inside > nv / 20);
  CHECK(inside < nv / 2);
}

#if defined(HBEO_CODEGEN_EXE)
TEST_CASE("hbeo-codegen refuses damaged and inconsistent files, exit code 1") {
  const std::string dir = "codegen_test_tmp";
  std::system(("mkdir -p " + dir).c_str());
  const std::vector<uint8_t> good = file_bytes(HBEO_DEFAULT_MODEL_HBW);
  auto run = [&](const std::vector<uint8_t>& bytes, const std::string& tag) {
    const std::string path = dir + "/" + tag + ".hbw";
    write_bytes(path, bytes);
    const std::string cmd = std::string(HBEO_CODEGEN_EXE) + " " + path + " --name t --out " + dir +
                            " > " + dir + "/" + tag + ".log 2>&1";
    int rc = std::system(cmd.c_str());
    std::ifstream log(dir + "/" + tag + ".log");
    std::stringstream ss;
    ss << log.rdbuf();
    INFO(tag << ": " << ss.str());
    return std::make_pair(WEXITSTATUS(rc), ss.str());
  };
  auto ok = run(good, "good");
  CHECK(ok.first == 0);
  {
    std::vector<uint8_t> b(good.begin(), good.begin() + long(good.size() / 2));
    auto r = run(b, "truncated");
    CHECK(r.first == 1);
    CHECK(r.second.find("truncated") != std::string::npos);
  }
  {
    std::vector<uint8_t> b = good;
    b[b.size() / 2] ^= 0x10;
    auto r = run(b, "crc");
    CHECK(r.first == 1);
    CHECK(r.second.find("CRC") != std::string::npos);
  }
  {
    std::vector<uint8_t> b = good;
    b[8] = 9;
    fix_crc(&b);
    auto r = run(b, "version");
    CHECK(r.first == 1);
    CHECK(r.second.find("version 9") != std::string::npos);
  }
  {
    // Inconsistent: claim 3 classes; the head no longer has the right size.
    WeightsFile wf = default_file();
    wf.set("classes", "car,airplane,sofa");
    std::vector<uint8_t> b;
    std::string err;
    REQUIRE(serialize_weights(wf, &b, &err));
    auto r = run(b, "head");
    CHECK(r.first == 1);
    CHECK(r.second.find("head") != std::string::npos);
  }
  {
    WeightsFile wf = default_file();
    wf.set("layer.3", "conv k=3 s=2 p=1 cin=64 cout=96 act=relu");
    std::vector<uint8_t> b;
    std::string err;
    REQUIRE(serialize_weights(wf, &b, &err));
    auto r = run(b, "shapes");
    CHECK(r.first == 1);
    CHECK(r.second.find("layer.") != std::string::npos);
  }
  {
    std::vector<uint8_t> b = good;
    auto r = run(b, "noname");
    const std::string cmd = std::string(HBEO_CODEGEN_EXE) + " " + dir + "/noname.hbw > /dev/null 2>&1";
    CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 2);  // usage error
  }
  {
    // --set-pose-classes: a copy with the key set (tensors unchanged), then
    // removed again with 'all' (the original bytes); a class the model does
    // not have is refused.
    const std::string in = dir + "/good.hbw", set = dir + "/set.hbw", back = dir + "/back.hbw";
    auto tool = [&](const std::string& args) {
      return WEXITSTATUS(std::system((std::string(HBEO_CODEGEN_EXE) + " " + args + " > /dev/null 2>&1").c_str()));
    };
    REQUIRE(tool(in + " --set-pose-classes airplane,car --out " + set) == 0);
    WeightsFile a = default_file(), b;
    std::string err;
    REQUIRE(read_weights(set, &b, &err));
    REQUIRE(b.get("pose_classes") != nullptr);
    CHECK(*b.get("pose_classes") == "airplane,car");
    for (std::size_t i = 0; i + 1 < b.meta.size(); ++i)  // where hbeo-train export writes it
      if (b.meta[i].first == "classes") CHECK(b.meta[i + 1].first == "pose_classes");
    REQUIRE(a.tensors.size() == b.tensors.size());
    for (std::size_t i = 0; i < a.tensors.size(); ++i) CHECK(a.tensors[i].data == b.tensors[i].data);
    ModelSpec spec;
    REQUIRE(parse_model(b, &spec, &err));
    for (std::size_t i = 0; i < spec.classes.size(); ++i)
      CHECK(bool(spec.no_pose_classes >> i & 1u) == (spec.classes[i] != "car" && spec.classes[i] != "airplane"));
    REQUIRE(tool(set + " --set-pose-classes all --out " + back) == 0);
    WeightsFile plain = default_file();
    plain.meta.erase(std::remove_if(plain.meta.begin(), plain.meta.end(),
                                    [](const auto& kv) { return kv.first == "pose_classes"; }),
                     plain.meta.end());
    std::vector<uint8_t> want;
    REQUIRE(serialize_weights(plain, &want, &err));
    CHECK(file_bytes(back) == want);
    CHECK(tool(in + " --set-pose-classes car,boat --out " + dir + "/boat.hbw") == 1);
    CHECK(tool(in + " --set-pose-classes car") == 2);  // no --out
  }
  // Same input twice: byte-identical files.
  const std::string cmd = std::string(HBEO_CODEGEN_EXE) + " " + HBEO_DEFAULT_MODEL_HBW +
                          " --name twice --out " + dir + " > /dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  auto h1 = file_bytes(dir + "/twice_model.h"), c1 = file_bytes(dir + "/twice_model.cpp");
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(h1 == file_bytes(dir + "/twice_model.h"));
  CHECK(c1 == file_bytes(dir + "/twice_model.cpp"));
}
#endif

TEST_CASE("weights_crc is the file's stored CRC, different for different models") {
  uint32_t crcs[2];
  for (int i = 0; i < 2; ++i) {
    RandomModelOptions o;
    o.seed = 11 + i;
    const WeightsFile wf = make_random_model(o);
    std::vector<uint8_t> bytes;
    std::string err;
    REQUIRE(serialize_weights(wf, &bytes, &err));
    uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
    LoadedModel lm;
    REQUIRE(load_model(wf, "m", &lm, &err));
    CHECK(lm.desc.weights_crc == stored);
    crcs[i] = lm.desc.weights_crc;
  }
  CHECK(crcs[0] != crcs[1]);
}
