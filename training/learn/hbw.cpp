#include "hbw.h"

#include <cstring>
#include <fstream>
#include <sstream>

#ifdef HBEO_HAVE_CODEGEN_LIB
#include "weights_file.h"
#endif

namespace hbeo::learn {

const std::string* HbwFile::get(const std::string& key) const {
  for (const auto& kv : meta)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

const HbwTensor* HbwFile::tensor(const std::string& name) const {
  for (const auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

uint32_t crc32_ieee(const uint8_t* p, size_t n, uint32_t crc) {
  static uint32_t table[256];
  static bool init = false;
  if (!init) {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    init = true;
  }
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

namespace {

void put_u32(std::vector<uint8_t>* b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(uint8_t(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>* b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b->push_back(uint8_t(v >> (8 * i)));
}
uint32_t get_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
uint64_t get_u64(const uint8_t* p) { return uint64_t(get_u32(p)) | uint64_t(get_u32(p + 4)) << 32; }
size_t align64(size_t x) { return (x + 63) & ~size_t(63); }

HbwTensor make_f32(const std::string& name, const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  HbwTensor h;
  h.name = name;
  h.dtype = 1;
  for (int64_t i = 0; i < c.dim(); ++i) h.shape.push_back(uint32_t(c.size(i)));
  h.bytes.resize(size_t(c.numel()) * 4);
  std::memcpy(h.bytes.data(), c.data_ptr<float>(), h.bytes.size());
  return h;
}

torch::Tensor to_tensor(const HbwTensor& t) {
  std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
  return torch::from_blob(const_cast<uint8_t*>(t.bytes.data()), shape, torch::kFloat32).clone();
}

std::map<std::string, std::string> parse_fields(const std::string& s, std::string* kind) {
  std::istringstream is(s);
  is >> *kind;
  std::map<std::string, std::string> out;
  std::string tok;
  while (is >> tok) {
    const auto eq = tok.find('=');
    if (eq != std::string::npos) out[tok.substr(0, eq)] = tok.substr(eq + 1);
  }
  return out;
}

}  // namespace

#ifdef HBEO_HAVE_CODEGEN_LIB
// The shared container code (codegen/weights_file.h) writes and reads the file.
bool write_hbw(const std::string& path, const HbwFile& f, std::string* error) {
  codegen::WeightsFile w;
  w.meta = f.meta;
  for (const auto& t : f.tensors) {
    if (t.dtype == 1)
      w.add_f32(t.name, t.shape, t.f32());
    else
      w.add_s8(t.name, t.shape, reinterpret_cast<const int8_t*>(t.bytes.data()));
  }
  return codegen::write_weights(path, w, error);
}

bool read_hbw(const std::string& path, HbwFile* f, std::string* error) {
  codegen::WeightsFile w;
  if (!codegen::read_weights(path, &w, error)) return false;
  f->meta = w.meta;
  f->tensors.clear();
  for (const auto& t : w.tensors) {
    HbwTensor h;
    h.name = t.name;
    h.dtype = uint32_t(t.dtype);
    h.shape.assign(t.shape, t.shape + t.ndim);
    h.bytes = t.data;
    f->tensors.push_back(std::move(h));
  }
  return true;
}
#else
bool write_hbw(const std::string& path, const HbwFile& f, std::string* error) {
  return write_hbw_own(path, f, error);
}
bool read_hbw(const std::string& path, HbwFile* f, std::string* error) {
  return read_hbw_own(path, f, error);
}
#endif

bool write_hbw_own(const std::string& path, const HbwFile& f, std::string* error) {
  std::string meta;
  for (const auto& kv : f.meta) meta += kv.first + "=" + kv.second + "\n";
  std::vector<uint8_t> b;
  for (char ch : {'H', 'B', 'E', 'O', 'W', 'T', '0', '1'}) b.push_back(uint8_t(ch));
  put_u32(&b, 1);
  put_u32(&b, uint32_t(meta.size()));
  put_u32(&b, uint32_t(f.tensors.size()));
  put_u32(&b, 0);
  std::vector<uint64_t> offs;
  uint64_t data_bytes = 0;
  for (const auto& t : f.tensors) {  // each starts at a multiple of 64, no tail padding
    offs.push_back(align64(data_bytes));
    data_bytes = offs.back() + t.bytes.size();
  }
  put_u64(&b, data_bytes);
  b.insert(b.end(), meta.begin(), meta.end());
  for (size_t i = 0; i < f.tensors.size(); ++i) {
    const auto& t = f.tensors[i];
    char name[64] = {0};
    if (t.name.size() >= 64 || t.shape.empty() || t.shape.size() > 4) {
      if (error) *error = path + ": bad tensor " + t.name;
      return false;
    }
    std::memcpy(name, t.name.data(), t.name.size());
    b.insert(b.end(), name, name + 64);
    put_u32(&b, t.dtype);
    put_u32(&b, uint32_t(t.shape.size()));
    for (size_t k = 0; k < 4; ++k) put_u32(&b, k < t.shape.size() ? t.shape[k] : 1);
    put_u64(&b, offs[i]);
    put_u64(&b, t.bytes.size());
    b.insert(b.end(), 24, 0);  // zero tail up to the 128-byte entry
  }
  b.resize(align64(b.size()), 0);
  const size_t D = b.size();
  b.resize(D + data_bytes, 0);
  for (size_t i = 0; i < f.tensors.size(); ++i)
    std::memcpy(b.data() + D + offs[i], f.tensors[i].bytes.data(), f.tensors[i].bytes.size());
  put_u32(&b, crc32_ieee(b.data(), b.size()));
  std::ofstream o(path, std::ios::binary);
  o.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  if (!o) {
    if (error) *error = path + ": write failed";
    return false;
  }
  return true;
}

bool read_hbw_own(const std::string& path, HbwFile* f, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open");
  std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (b.size() < 36 || std::memcmp(b.data(), "HBEOWT01", 8) != 0) return fail("not an .hbw file");
  if (get_u32(&b[8]) != 1) return fail("unsupported version");
  const uint64_t meta_bytes = get_u32(&b[12]), count = get_u32(&b[16]);
  const uint64_t data_bytes = get_u64(&b[24]);
  const uint64_t table = 32 + meta_bytes;
  if (count > 4096 || table + count * 128 > b.size()) return fail("truncated header");
  const uint64_t D = align64(table + count * 128);
  if (D + data_bytes + 4 != b.size()) return fail("size mismatch");
  if (crc32_ieee(b.data(), b.size() - 4) != get_u32(&b[b.size() - 4])) return fail("CRC mismatch");
  f->meta.clear();
  f->tensors.clear();
  std::istringstream ms(std::string(b.begin() + 32, b.begin() + table));
  std::string line;
  while (std::getline(ms, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) return fail("bad metadata line");
    f->meta.emplace_back(line.substr(0, eq), line.substr(eq + 1));
  }
  for (uint64_t i = 0; i < count; ++i) {
    const uint8_t* e = &b[table + i * 128];
    HbwTensor t;
    t.name = std::string(reinterpret_cast<const char*>(e), strnlen(reinterpret_cast<const char*>(e), 64));
    t.dtype = get_u32(e + 64);
    const uint32_t nd = get_u32(e + 68);
    if (nd < 1 || nd > 4 || (t.dtype != 1 && t.dtype != 2)) return fail("bad tensor entry " + t.name);
    uint64_t n = 1;
    for (uint32_t k = 0; k < nd; ++k) {
      t.shape.push_back(get_u32(e + 72 + 4 * k));
      n *= t.shape.back();
    }
    const uint64_t off = get_u64(e + 88), nb = get_u64(e + 96);
    if (nb != n * (t.dtype == 1 ? 4 : 1) || off % 64 || off + nb > data_bytes)
      return fail("bad tensor extent " + t.name);
    t.bytes.assign(b.begin() + D + off, b.begin() + D + off + nb);
    f->tensors.push_back(std::move(t));
  }
  return true;
}

HbwFile export_hbw(HbeoNet& net, const Subspace& sub, const ExportInfo& info) {
  torch::NoGradGuard ng;
  const NetConfig& c = net->cfg;
  HbwFile f;
  auto kv = [&](const std::string& k, const std::string& v) { f.meta.emplace_back(k, v); };
  std::string classes;
  for (size_t i = 0; i < info.classes.size(); ++i) classes += (i ? "," : "") + info.classes[i];
  std::ostringstream ss;
  kv("format", "hbeo-weights");
  kv("head", head_name(c.head));
  kv("classes", classes);
  kv("input", std::to_string(c.input));
  auto fstr = [](double v) { std::ostringstream o; o.precision(9); o << v; return o.str(); };
  kv("adapter.margin", fstr(info.adapter_margin));
  kv("adapter.background", fstr(info.adapter_background));
  kv("grid", std::to_string(sub.grid));
  kv("shape_dim", std::to_string(c.shape_dim));
  {
    std::ostringstream t;  // a float: 7 digits give it back exactly as written
    t.precision(7);
    t << info.shape_threshold;
    kv("shape_threshold", t.str());
  }
  if (c.head == Head::kMdn) {
    kv("mdn.components", std::to_string(c.components));
    kv("mdn.var_eps", fstr(c.var_eps));
  }
  const size_t L = c.channels.size();
  kv("layers", std::to_string(L + 2));
  int cin = 1;
  for (size_t i = 0; i < L; ++i) {
    kv("layer." + std::to_string(i), "conv k=3 s=" + std::to_string(c.strides[i]) +
                                         " p=1 cin=" + std::to_string(cin) +
                                         " cout=" + std::to_string(c.channels[i]) + " act=relu");
    cin = c.channels[i];
    // BatchNorm (eval) folded: y = gamma (conv - mean) / sqrt(var + eps) + beta.
    auto& bn = net->bns[i];
    const auto scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
    const auto w = net->convs[i]->weight * scale.view({-1, 1, 1, 1});
    const auto bias = bn->bias - bn->running_mean * scale;
    f.tensors.push_back(make_f32("layer." + std::to_string(i) + ".weight", w.permute({2, 3, 1, 0})));
    f.tensors.push_back(make_f32("layer." + std::to_string(i) + ".bias", bias));
  }
  kv("layer." + std::to_string(L), "fc in=" + std::to_string(c.flat()) + " out=" +
                                       std::to_string(c.fc) + " act=relu");
  kv("layer." + std::to_string(L + 1), "fc in=" + std::to_string(c.fc) + " out=" +
                                           std::to_string(c.head_outputs()) + " act=none");
  {
    // First fc: libtorch flattens NCHW (c, h, w); the runtime flattens NHWC.
    const int hw = c.out_hw();
    const auto w = net->fc1->weight.view({c.fc, c.channels.back(), hw, hw})
                       .permute({0, 2, 3, 1}).reshape({c.fc, c.flat()});
    f.tensors.push_back(make_f32("layer." + std::to_string(L) + ".weight", w.t()));
    f.tensors.push_back(make_f32("layer." + std::to_string(L) + ".bias", net->fc1->bias));
  }
  {
    // Head: undo the shape-target standardisation so the file predicts
    // coefficients in basis units (o' = std * t + mean).
    auto w = net->fc2->weight.clone();
    auto b = net->fc2->bias.clone();
    for (int j = 0; j < c.shape_dim && j < int(info.target_std.size()); ++j) {
      w[j] *= info.target_std[j];
      b[j] = b[j] * info.target_std[j] + info.target_mean[j];
    }
    f.tensors.push_back(make_f32("layer." + std::to_string(L + 1) + ".weight", w.t()));
    f.tensors.push_back(make_f32("layer." + std::to_string(L + 1) + ".bias", b));
  }
  {
    HbwTensor t;
    t.name = "subspace.basis";
    t.dtype = 2;
    t.shape = {uint32_t(sub.dim), uint32_t(sub.n_voxels())};
    t.bytes.resize(sub.q_basis.size());
    std::memcpy(t.bytes.data(), sub.q_basis.data(), t.bytes.size());
    f.tensors.push_back(std::move(t));
    f.tensors.push_back(make_f32("subspace.scale",
                                 torch::from_blob(const_cast<float*>(sub.q_scale.data()),
                                                  {int64_t(sub.q_scale.size())}, torch::kFloat32)));
  }
  for (const auto& p : info.provenance) kv(p.first, p.second);
  return f;
}

bool HbwModule::load(const HbwFile& f, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  layers_.clear();
  const std::string* in = f.get("input");
  const std::string* nl = f.get("layers");
  if (!in || !nl) return fail("missing input/layers");
  input = std::stoi(*in);
  const int n = std::stoi(*nl);
  for (int i = 0; i < n; ++i) {
    const std::string* desc = f.get("layer." + std::to_string(i));
    const HbwTensor* w = f.tensor("layer." + std::to_string(i) + ".weight");
    const HbwTensor* b = f.tensor("layer." + std::to_string(i) + ".bias");
    if (!desc || !w || !b || w->dtype != 1 || b->dtype != 1) return fail("layer " + std::to_string(i) + " incomplete");
    std::string kind;
    auto fields = parse_fields(*desc, &kind);
    Layer l;
    l.relu = fields["act"] == "relu";
    l.b = to_tensor(*b).reshape({-1});
    if (kind == "conv") {
      l.conv = true;
      l.stride = std::stoi(fields["s"]);
      l.pad = std::stoi(fields["p"]);
      l.w = to_tensor(*w).permute({3, 2, 0, 1}).contiguous();  // HWIO -> OIHW
    } else if (kind == "fc") {
      l.w = to_tensor(*w).reshape({std::stoi(fields["in"]), std::stoi(fields["out"])}).t().contiguous();
    } else {
      return fail("unknown layer kind " + kind);
    }
    layers_.push_back(std::move(l));
  }
  return true;
}

torch::Tensor HbwModule::forward(const torch::Tensor& x0) const {
  torch::NoGradGuard ng;
  torch::Tensor x = x0;
  bool flat = false;
  for (const auto& l : layers_) {
    if (l.conv) {
      x = torch::conv2d(x, l.w, l.b, l.stride, l.pad);
    } else {
      if (!flat) x = x.permute({0, 2, 3, 1}).reshape({x.size(0), -1});  // NHWC order
      flat = true;
      x = torch::addmm(l.b, x, l.w.t());
    }
    if (l.relu) x = torch::relu(x);
  }
  return x;
}

std::vector<float> HbwModule::forward(const float* crop) const {
  const auto x = torch::from_blob(const_cast<float*>(crop), {1, 1, input, input}, torch::kFloat32);
  const auto y = forward(x).contiguous();
  return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

}  // namespace hbeo::learn
