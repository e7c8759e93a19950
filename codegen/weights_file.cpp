#include "weights_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace hbeo::codegen {
namespace {

// Bounds shared with the runtime's model validation (runtime/include/hbeo/model.h).
constexpr int kMaxLayers = 32;
constexpr int kMaxClasses = 16;
constexpr int kMaxShapeDim = 1024;
constexpr int kMaxComponents = 8;
constexpr int kMaxInput = 128;
constexpr int kMaxGrid = 64;

uint32_t rd32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 |
         uint32_t(p[3]) << 24;
}
uint64_t rd64(const uint8_t* p) {
  return uint64_t(rd32(p)) | uint64_t(rd32(p + 4)) << 32;
}
void wr32(std::vector<uint8_t>* v, uint32_t x) {
  for (int i = 0; i < 4; ++i) v->push_back(uint8_t(x >> (8 * i)));
}
void wr64(std::vector<uint8_t>* v, uint64_t x) {
  wr32(v, uint32_t(x));
  wr32(v, uint32_t(x >> 32));
}
std::size_t round_up(std::size_t x, std::size_t a) { return (x + a - 1) / a * a; }

bool fail(std::string* err, const std::string& msg) {
  if (err) *err = msg;
  return false;
}

bool parse_int(const std::string& s, int* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  long v = std::strtol(s.c_str(), &end, 10);
  if (*end != '\0' || v < -(1L << 30) || v > (1L << 30)) return false;
  *out = static_cast<int>(v);
  return true;
}

bool parse_float(const std::string& s, float* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  float v = std::strtof(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

std::string shape_str(const Tensor& t) {
  std::string s = "[";
  for (uint32_t i = 0; i < t.ndim && i < 4; ++i) {
    if (i) s += ",";
    s += std::to_string(t.shape[i]);
  }
  return s + "]";
}

// Checks a tensor's dtype and exact shape.
bool expect_tensor(const WeightsFile& wf, const std::string& name, DType dt,
                   const std::vector<uint32_t>& shape, std::string* err) {
  const Tensor* t = wf.find(name);
  if (!t) return fail(err, "missing tensor '" + name + "'");
  if (t->dtype != dt)
    return fail(err, "tensor '" + name + "' has the wrong dtype");
  bool same = t->ndim == shape.size();
  for (std::size_t i = 0; same && i < shape.size(); ++i)
    same = t->shape[i] == shape[i];
  if (!same) {
    std::string want = "[";
    for (std::size_t i = 0; i < shape.size(); ++i)
      want += (i ? "," : "") + std::to_string(shape[i]);
    return fail(err, "tensor '" + name + "' has shape " + shape_str(*t) +
                         ", the graph needs " + want + "]");
  }
  return true;
}

}  // namespace

std::size_t dtype_size(DType t) { return t == DType::kS8 ? 1 : 4; }

std::size_t Tensor::numel() const {
  std::size_t n = 1;
  for (uint32_t i = 0; i < ndim && i < 4; ++i) n *= shape[i];
  return n;
}

void WeightsFile::set(const std::string& key, const std::string& value) {
  for (auto& kv : meta) {
    if (kv.first == key) {
      kv.second = value;
      return;
    }
  }
  meta.emplace_back(key, value);
}

const std::string* WeightsFile::get(const std::string& key) const {
  for (const auto& kv : meta)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

const Tensor* WeightsFile::find(const std::string& name) const {
  for (const auto& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

static Tensor& add_tensor(WeightsFile* wf, const std::string& name, DType dt,
                          const std::vector<uint32_t>& shape,
                          const void* values) {
  Tensor t;
  t.name = name;
  t.dtype = dt;
  t.ndim = static_cast<uint32_t>(shape.size());
  for (std::size_t i = 0; i < shape.size() && i < 4; ++i) t.shape[i] = shape[i];
  t.data.resize(t.numel() * dtype_size(dt));
  if (values && !t.data.empty()) std::memcpy(t.data.data(), values, t.data.size());
  wf->tensors.push_back(std::move(t));
  return wf->tensors.back();
}

Tensor& WeightsFile::add_f32(const std::string& name,
                             const std::vector<uint32_t>& shape,
                             const float* values) {
  return add_tensor(this, name, DType::kF32, shape, values);
}

Tensor& WeightsFile::add_s8(const std::string& name,
                            const std::vector<uint32_t>& shape,
                            const int8_t* values) {
  return add_tensor(this, name, DType::kS8, shape, values);
}

uint32_t crc32_ieee(const uint8_t* data, std::size_t n, uint32_t crc) {
  static uint32_t table[256];
  static bool ready = false;
  if (!ready) {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    ready = true;
  }
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

namespace {

// A metadata byte the format refuses: control characters other than the
// line separator '\n' and tab, and DEL. (Bytes >= 0x80 pass: UTF-8 text.)
bool bad_meta_byte(unsigned char c) { return (c < 0x20 && c != '\t' && c != '\n') || c == 0x7F; }

std::string byte_hex(unsigned char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", unsigned(c));
  return buf;
}

std::string u64s(uint64_t v) { return std::to_string(v); }

}  // namespace

bool valid_tensor_name(const std::string& n) {
  if (n.empty() || n.size() > kMaxTensorName) return false;
  auto alpha = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; };
  if (!alpha(n[0])) return false;
  for (char c : n)
    if (!(alpha(c) || (c >= '0' && c <= '9') || c == '.')) return false;
  return true;
}

bool known_tensor_name(const std::string& n) {
  if (n == "subspace.basis" || n == "subspace.scale" || n == "subspace.mean" || n == "library.bits" ||
      n == "library.class")
    return true;
  // layer.<i>.weight / layer.<i>.bias, i a decimal without leading zeros.
  if (n.rfind("layer.", 0) != 0) return false;
  std::size_t i = 6, j = i;
  while (j < n.size() && n[j] >= '0' && n[j] <= '9') ++j;
  if (j == i || j - i > 9 || (n[i] == '0' && j - i > 1)) return false;
  const std::string rest = n.substr(j);
  return rest == ".weight" || rest == ".bias";
}

bool checked_numel(const uint32_t* shape, uint32_t ndim, uint64_t limit, uint64_t* out) {
  if (ndim < 1 || ndim > 4) return false;
  uint64_t n = 1;
  for (uint32_t k = 0; k < ndim; ++k) {
    if (shape[k] == 0 || n > limit / shape[k]) return false;  // before the multiply
    n *= shape[k];
  }
  *out = n;
  return true;
}

bool parse_weights(const uint8_t* b, std::size_t n, WeightsFile* out,
                   std::string* err) {
  *out = WeightsFile();
  if (n < kHeaderBytes + 4)
    return fail(err, "truncated: " + u64s(n) + " bytes, shorter than the 32-byte header and the CRC");
  if (std::memcmp(b, kWeightsMagic, 8) != 0)
    return fail(err, "header field 'magic': not an hbeo weights file (bad magic)");
  const uint32_t version = rd32(b + 8);
  if (version != kWeightsVersion)
    return fail(err, "header field 'version': unsupported weights version " + std::to_string(version) +
                         " (this build reads version 1)");
  const uint64_t meta_bytes = rd32(b + 12);
  const uint64_t count = rd32(b + 16);
  const uint32_t reserved = rd32(b + 20);
  const uint64_t data_bytes = rd64(b + 24);
  if (reserved != 0)
    return fail(err, "header field 'reserved' is " + std::to_string(reserved) + ", must be 0");
  if (count > kMaxTensorCount)
    return fail(err, "header field 'tensor_count' = " + u64s(count) + " exceeds " +
                         std::to_string(kMaxTensorCount));
  if (data_bytes > kMaxDataBytes)
    return fail(err, "header field 'data_bytes' = " + u64s(data_bytes) + " exceeds 2^40");
  // Every extent below is compared with what is left of the file before it is
  // added, so no sum can wrap (n >= 36, meta_bytes < 2^32, count <= 4096).
  const uint64_t body = n - 4;  // bytes before the CRC
  const uint64_t table_at = kHeaderBytes + meta_bytes;
  if (meta_bytes > body - kHeaderBytes)
    return fail(err, "truncated: header field 'meta_bytes' = " + u64s(meta_bytes) +
                         " runs past the end of the " + u64s(n) + "-byte file");
  const uint64_t table_bytes = count * kTensorEntryBytes;
  if (table_bytes > body - table_at)
    return fail(err, "truncated: the tensor table (header field 'tensor_count' = " + u64s(count) +
                         ") runs past the end of the " + u64s(n) + "-byte file");
  const uint64_t d = round_up(table_at + table_bytes, kDataAlign);
  if (d > body || data_bytes > body - d)
    return fail(err, "truncated: header fields say " + u64s(d) + " + data_bytes " + u64s(data_bytes) +
                         " + 4 bytes, the file has " + u64s(n));
  if (d + data_bytes != body)
    return fail(err, "header field 'data_bytes' = " + u64s(data_bytes) + " leaves " +
                         u64s(body - d - data_bytes) + " trailing bytes after the data");
  const uint32_t want = rd32(b + body);
  const uint32_t got = crc32_ieee(b, body);
  if (want != got) return fail(err, "corrupted: CRC-32 mismatch (field 'crc')");

  // Metadata: key=value lines, each ended by '\n'.
  const char* meta = reinterpret_cast<const char*>(b + kHeaderBytes);
  std::size_t pos = 0, line_no = 0;
  while (pos < meta_bytes) {
    ++line_no;
    std::size_t nl = pos;
    while (nl < meta_bytes && meta[nl] != '\n') {
      if (bad_meta_byte(static_cast<unsigned char>(meta[nl])))
        return fail(err, "metadata line " + std::to_string(line_no) + ": control byte " +
                             byte_hex(static_cast<unsigned char>(meta[nl])));
      ++nl;
    }
    if (nl == meta_bytes) return fail(err, "metadata: last line lacks '\\n'");
    std::string line(meta + pos, nl - pos);
    pos = nl + 1;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0)
      return fail(err, "metadata line " + std::to_string(line_no) + ": not key=value: '" + line + "'");
    std::string key = line.substr(0, eq);
    if (out->get(key)) return fail(err, "metadata: duplicate key '" + key + "'");
    out->meta.emplace_back(key, line.substr(eq + 1));
  }

  for (uint64_t at = table_at + table_bytes; at < d; ++at)
    if (b[at] != 0)
      return fail(err, "padding between the tensor table and the data is not zero (byte " + u64s(at) + ")");

  for (uint64_t i = 0; i < count; ++i) {
    const uint8_t* e = b + table_at + i * kTensorEntryBytes;
    const std::string which = "tensor " + u64s(i);
    std::size_t len = 0;
    while (len < kTensorNameBytes && e[len] != 0) ++len;
    if (len == 0) return fail(err, which + ": field 'name' is empty");
    if (len == kTensorNameBytes)
      return fail(err, which + ": field 'name' is not NUL-terminated within 64 bytes");
    for (std::size_t k = len; k < kTensorNameBytes; ++k)
      if (e[k] != 0) return fail(err, which + ": field 'name' has bytes after its NUL");
    Tensor t;
    t.name.assign(reinterpret_cast<const char*>(e), len);
    if (!valid_tensor_name(t.name)) {
      std::string shown;  // printable, so the message itself is safe to print
      for (char c : t.name)
        shown += (c >= 0x20 && c < 0x7F) ? std::string(1, c) : "\\x" + byte_hex(static_cast<unsigned char>(c)).substr(2);
      return fail(err, which + ": field 'name' '" + shown +
                           "' does not match [A-Za-z_][A-Za-z0-9_.]*");
    }
    const std::string tn = "tensor '" + t.name + "'";
    const uint32_t dt = rd32(e + 64);
    if (dt != 1 && dt != 2)
      return fail(err, tn + ": field 'dtype' = " + std::to_string(dt) + " (1 = f32, 2 = s8)");
    t.dtype = static_cast<DType>(dt);
    t.ndim = rd32(e + 68);
    if (t.ndim < 1 || t.ndim > 4)
      return fail(err, tn + ": field 'ndim' = " + std::to_string(t.ndim) + ", must be 1..4");
    for (int k = 0; k < 4; ++k) {
      t.shape[k] = rd32(e + 72 + 4 * k);
      if (t.shape[k] == 0)
        return fail(err, tn + ": field 'shape[" + std::to_string(k) + "]' is 0");
      if (uint32_t(k) >= t.ndim && t.shape[k] != 1)
        return fail(err, tn + ": field 'shape[" + std::to_string(k) + "]' is unused (ndim " +
                             std::to_string(t.ndim) + ") but not 1");
    }
    uint64_t numel = 0;
    if (!checked_numel(t.shape, t.ndim, kMaxTensorElements, &numel))
      return fail(err, tn + ": field 'shape' " + shape_str(t) + " has more than 2^36 elements");
    const uint64_t off = rd64(e + 88), nbytes = rd64(e + 96);
    for (std::size_t k = 104; k < kTensorEntryBytes; ++k)
      if (e[k] != 0) return fail(err, tn + ": the entry's reserved bytes 104..127 are not zero");
    if (nbytes != numel * dtype_size(t.dtype))
      return fail(err, tn + ": field 'nbytes' = " + u64s(nbytes) + ", its shape " + shape_str(t) +
                           " needs " + u64s(numel * dtype_size(t.dtype)));
    if (off % kDataAlign != 0)
      return fail(err, tn + ": field 'offset' = " + u64s(off) + " is not a multiple of 64");
    if (off > data_bytes || nbytes > data_bytes - off)
      return fail(err, tn + ": field 'offset' = " + u64s(off) + " + nbytes " + u64s(nbytes) +
                           " lies outside the " + u64s(data_bytes) + "-byte data block");
    if (out->find(t.name)) return fail(err, "duplicate tensor '" + t.name + "' (field 'name')");
    t.data.assign(b + d + off, b + d + off + nbytes);
    out->tensors.push_back(std::move(t));
  }
  return true;
}

bool read_weights(const std::string& path, WeightsFile* out, std::string* err) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return fail(err, "cannot open '" + path + "'");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                             std::istreambuf_iterator<char>());
  if (!parse_weights(bytes.data(), bytes.size(), out, err)) {
    if (err) *err = path + ": " + *err;
    return false;
  }
  return true;
}

bool serialize_weights(const WeightsFile& wf, std::vector<uint8_t>* out,
                       std::string* err) {
  std::string meta;
  for (std::size_t i = 0; i < wf.meta.size(); ++i) {
    const auto& kv = wf.meta[i];
    if (kv.first.empty() || kv.first.find_first_of("=\n") != std::string::npos ||
        kv.second.find('\n') != std::string::npos)
      return fail(err, "metadata key/value with '=' or newline: '" + kv.first + "'");
    for (char c : kv.first + kv.second)
      if (bad_meta_byte(static_cast<unsigned char>(c)))
        return fail(err, "metadata '" + kv.first + "': control byte " +
                             byte_hex(static_cast<unsigned char>(c)));
    for (std::size_t j = 0; j < i; ++j)
      if (wf.meta[j].first == kv.first) return fail(err, "metadata: duplicate key '" + kv.first + "'");
    meta += kv.first + "=" + kv.second + "\n";
  }
  if (meta.size() > 0xFFFFFFFFu) return fail(err, "metadata larger than 4 GiB");
  if (wf.tensors.size() > kMaxTensorCount)
    return fail(err, "more than " + std::to_string(kMaxTensorCount) + " tensors");
  std::vector<uint64_t> offsets;
  uint64_t data_bytes = 0;
  for (std::size_t i = 0; i < wf.tensors.size(); ++i) {
    const Tensor& t = wf.tensors[i];
    if (!valid_tensor_name(t.name))
      return fail(err, "tensor name '" + t.name + "' does not match [A-Za-z_][A-Za-z0-9_.]* (1..63 bytes)");
    for (std::size_t j = 0; j < i; ++j)
      if (wf.tensors[j].name == t.name) return fail(err, "duplicate tensor '" + t.name + "'");
    if (t.dtype != DType::kF32 && t.dtype != DType::kS8)
      return fail(err, "tensor '" + t.name + "': unknown dtype");
    uint64_t numel = 0;
    if (!checked_numel(t.shape, t.ndim, kMaxTensorElements, &numel))
      return fail(err, "tensor '" + t.name + "': ndim 1..4, dimensions >= 1, at most 2^36 elements");
    if (t.data.size() != numel * dtype_size(t.dtype))
      return fail(err, "tensor '" + t.name + "': data size does not match its shape");
    data_bytes = round_up(data_bytes, kDataAlign);
    if (t.data.size() > kMaxDataBytes - data_bytes) return fail(err, "tensor data larger than 2^40 bytes");
    offsets.push_back(data_bytes);
    data_bytes += t.data.size();
  }
  std::vector<uint8_t>& v = *out;
  v.assign(8, 0);
  std::memcpy(v.data(), kWeightsMagic, 8);
  wr32(&v, kWeightsVersion);
  wr32(&v, static_cast<uint32_t>(meta.size()));
  wr32(&v, static_cast<uint32_t>(wf.tensors.size()));
  wr32(&v, 0);
  wr64(&v, data_bytes);
  std::size_t meta_at = v.size();
  v.resize(meta_at + meta.size());
  if (!meta.empty()) std::memcpy(&v[meta_at], meta.data(), meta.size());
  for (std::size_t i = 0; i < wf.tensors.size(); ++i) {
    const Tensor& t = wf.tensors[i];
    std::size_t at = v.size();
    v.resize(at + kTensorEntryBytes, 0);
    std::memcpy(&v[at], t.name.data(), t.name.size());
    std::vector<uint8_t> rest;
    wr32(&rest, static_cast<uint32_t>(t.dtype));
    wr32(&rest, t.ndim);
    for (int k = 0; k < 4; ++k) wr32(&rest, uint32_t(k) < t.ndim ? t.shape[k] : 1);
    wr64(&rest, offsets[i]);
    wr64(&rest, t.data.size());
    std::memcpy(&v[at + 64], rest.data(), rest.size());
  }
  std::size_t d = round_up(v.size(), kDataAlign);
  v.resize(d + data_bytes, 0);
  for (std::size_t i = 0; i < wf.tensors.size(); ++i) {
    const Tensor& t = wf.tensors[i];
    if (!t.data.empty()) std::memcpy(&v[d + offsets[i]], t.data.data(), t.data.size());
  }
  wr32(&v, crc32_ieee(v.data(), v.size()));
  return true;
}

bool write_weights(const std::string& path, const WeightsFile& wf,
                   std::string* err) {
  std::vector<uint8_t> bytes;
  if (!serialize_weights(wf, &bytes, err)) return false;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return fail(err, "cannot write '" + path + "'");
  f.write(reinterpret_cast<const char*>(bytes.data()),
          static_cast<std::streamsize>(bytes.size()));
  if (!f) return fail(err, "write failed: '" + path + "'");
  return true;
}

bool parse_layer(const std::string& text, LayerSpec* out, std::string* err) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  if (words.empty()) return fail(err, "empty layer description");
  LayerSpec l;
  if (words[0] == "conv") {
    l.kind = LayerSpec::kConv;
  } else if (words[0] == "fc") {
    l.kind = LayerSpec::kFc;
  } else {
    return fail(err, "unknown layer op '" + words[0] + "'");
  }
  bool have_act = false;
  int seen = 0;
  for (std::size_t i = 1; i < words.size(); ++i) {
    std::size_t eq = words[i].find('=');
    if (eq == std::string::npos) return fail(err, "layer field without '=': " + words[i]);
    std::string k = words[i].substr(0, eq), v = words[i].substr(eq + 1);
    if (k == "act") {
      if (v == "relu") l.relu = true;
      else if (v == "none") l.relu = false;
      else return fail(err, "unknown activation '" + v + "'");
      have_act = true;
      continue;
    }
    int x = 0;
    if (!parse_int(v, &x)) return fail(err, "layer field '" + k + "' is not an integer");
    if (l.kind == LayerSpec::kConv) {
      if (k == "k") { l.k = x; seen |= 1; }
      else if (k == "s") { l.stride = x; seen |= 2; }
      else if (k == "p") { l.pad = x; seen |= 4; }
      else if (k == "cin") { l.cin = x; seen |= 8; }
      else if (k == "cout") { l.cout = x; seen |= 16; }
      else return fail(err, "unknown conv field '" + k + "'");
    } else {
      if (k == "in") { l.cin = x; seen |= 8; }
      else if (k == "out") { l.cout = x; seen |= 16; }
      else return fail(err, "unknown fc field '" + k + "'");
    }
  }
  int need = l.kind == LayerSpec::kConv ? 31 : 24;
  if (seen != need || !have_act) return fail(err, "layer '" + text + "' misses a field");
  if (l.cin < 1 || l.cout < 1) return fail(err, "layer '" + text + "': channels must be >= 1");
  // The runtime's bounds (runtime/src/model.cpp): conv cout <= 4096, fc out <= 65536.
  if (l.kind == LayerSpec::kConv && (l.cin > 4096 || l.cout > 4096))
    return fail(err, "layer '" + text + "': conv channels must be <= 4096");
  if (l.kind == LayerSpec::kFc && (l.cin > (1 << 24) || l.cout > 65536))
    return fail(err, "layer '" + text + "': fc in <= 2^24, out <= 65536");
  if (l.kind == LayerSpec::kConv &&
      (l.k < 1 || l.k > 7 || l.stride < 1 || l.stride > 4 || l.pad < 0 || l.pad >= l.k))
    return fail(err, "layer '" + text + "': kernel 1..7, stride 1..4, 0 <= pad < k");
  *out = l;
  return true;
}

std::string format_layer(const LayerSpec& l) {
  std::string act = l.relu ? "relu" : "none";
  if (l.kind == LayerSpec::kConv) {
    return "conv k=" + std::to_string(l.k) + " s=" + std::to_string(l.stride) +
           " p=" + std::to_string(l.pad) + " cin=" + std::to_string(l.cin) +
           " cout=" + std::to_string(l.cout) + " act=" + act;
  }
  return "fc in=" + std::to_string(l.cin) + " out=" + std::to_string(l.cout) +
         " act=" + act;
}

bool parse_model(const WeightsFile& wf, ModelSpec* out, std::string* err) {
  ModelSpec m;
  // Tensors first: every name must be one the generated C++ can carry, and
  // every data block must hold exactly its shape (checked before anything
  // below reads the data).
  for (const auto& t : wf.tensors) {
    if (!valid_tensor_name(t.name))
      return fail(err, "tensor name '" + t.name + "' does not match [A-Za-z_][A-Za-z0-9_.]* (1..63 bytes)");
    uint64_t numel = 0;
    if (t.dtype != DType::kF32 && t.dtype != DType::kS8)
      return fail(err, "tensor '" + t.name + "': unknown dtype");
    if (!checked_numel(t.shape, t.ndim, kMaxTensorElements, &numel) ||
        t.data.size() != numel * dtype_size(t.dtype))
      return fail(err, "tensor '" + t.name + "': shape " + shape_str(t) + " and data size " +
                           std::to_string(t.data.size()) + " disagree");
  }
  auto need = [&](const char* key, std::string* v) {
    const std::string* p = wf.get(key);
    if (!p) return fail(err, std::string("missing metadata key '") + key + "'");
    *v = *p;
    return true;
  };
  auto need_int = [&](const char* key, int* v, int lo, int hi) {
    std::string s;
    if (!need(key, &s)) return false;
    if (!parse_int(s, v) || *v < lo || *v > hi)
      return fail(err, std::string("metadata '") + key + "' = '" + s + "' must be an integer in " +
                           std::to_string(lo) + ".." + std::to_string(hi));
    return true;
  };
  auto need_float = [&](const char* key, float* v) {
    std::string s;
    if (!need(key, &s)) return false;
    if (!parse_float(s, v))
      return fail(err, std::string("metadata '") + key + "' = '" + s + "' is not a finite number");
    return true;
  };
  std::string s;
  if (!need("format", &s)) return false;
  if (s != "hbeo-weights") return fail(err, "metadata 'format' must be 'hbeo-weights'");
  if (!need("head", &s)) return false;
  if (s == "mdn") m.mdn = true;
  else if (s == "regression") m.mdn = false;
  else return fail(err, "metadata 'head' must be 'mdn' or 'regression', is '" + s + "'");
  if (!need("classes", &s)) return false;
  m.classes = split(s, ',');
  if (m.classes.empty() || int(m.classes.size()) > kMaxClasses)
    return fail(err, "classes: 1.." + std::to_string(kMaxClasses) + " names");
  for (const auto& c : m.classes) {
    bool good = !c.empty() && c.size() <= 31;
    for (char ch : c)
      good = good && ((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                      (ch >= '0' && ch <= '9') || ch == '_' || ch == '-');
    if (!good)
      return fail(err, "metadata 'classes': name '" + c + "' must be 1..31 bytes of [A-Za-z0-9_-]");
  }
  // Optional: the classes the model gives a pose for (absent: every class).
  m.no_pose_classes = 0;
  if (const std::string* pc = wf.get("pose_classes")) {
    uint32_t with_pose = 0;
    for (const auto& n : split(*pc, ',')) {  // "" or "a," name an empty class: refused below
      const auto it = std::find(m.classes.begin(), m.classes.end(), n);
      if (it == m.classes.end())
        return fail(err, "metadata 'pose_classes': '" + n + "' is not one of 'classes' (" + s + ")");
      const uint32_t bit = uint32_t(1) << (it - m.classes.begin());
      if (with_pose & bit) return fail(err, "metadata 'pose_classes': '" + n + "' is named twice");
      with_pose |= bit;
    }
    m.no_pose_classes = ((uint32_t(1) << m.classes.size()) - 1) & ~with_pose;  // <= kMaxClasses bits
  }
  if (!need_int("input", &m.input, 4, kMaxInput)) return false;
  if (!need_float("adapter.margin", &m.adapter_margin)) return false;
  if (m.adapter_margin < 0.0f || m.adapter_margin > 1.0f)
    return fail(err, "adapter.margin must be in [0, 1]");
  if (!need_float("adapter.background", &m.adapter_background)) return false;
  if (!need_int("grid", &m.grid, 4, kMaxGrid)) return false;
  if (m.grid % 4 != 0) return fail(err, "grid must be a multiple of 4");
  if (!need_int("shape_dim", &m.shape_dim, 1, kMaxShapeDim)) return false;
  if (!need_float("shape_threshold", &m.shape_threshold)) return false;
  if (m.mdn) {
    if (!need_int("mdn.components", &m.mdn_k, 1, kMaxComponents)) return false;
    if (!need_float("mdn.var_eps", &m.mdn_var_eps)) return false;
    if (!(m.mdn_var_eps > 0.0f)) return fail(err, "mdn.var_eps must be > 0");
  } else {
    m.mdn_k = 0;
    m.mdn_var_eps = 0.0f;
  }
  int n_layers = 0;
  if (!need_int("layers", &n_layers, 1, kMaxLayers)) return false;

  int h = m.input, w = m.input, c = 1;
  for (int i = 0; i < n_layers; ++i) {
    std::string key = "layer." + std::to_string(i);
    if (!need(key.c_str(), &s)) return false;
    LayerSpec l;
    std::string lerr;
    if (!parse_layer(s, &l, &lerr)) return fail(err, key + ": " + lerr);
    l.in_h = h;
    l.in_w = w;
    l.in_c = c;
    if (l.kind == LayerSpec::kConv) {
      if (h == 1 && w == 1 && i > 0 && m.layers.back().kind == LayerSpec::kFc)
        return fail(err, key + ": conv after fc");
      if (l.cin != c)
        return fail(err, key + ": cin=" + std::to_string(l.cin) + " but the input has " +
                             std::to_string(c) + " channels");
      int oh = (h + 2 * l.pad - l.k) / l.stride + 1;
      int ow = (w + 2 * l.pad - l.k) / l.stride + 1;
      if (h + 2 * l.pad < l.k || w + 2 * l.pad < l.k || oh < 1 || ow < 1)
        return fail(err, key + ": kernel larger than the padded input");
      l.out_h = oh;
      l.out_w = ow;
      l.out_c = l.cout;
    } else {
      if (l.cin != h * w * c)
        return fail(err, key + ": in=" + std::to_string(l.cin) + " but the input has " +
                             std::to_string(h * w * c) + " values");
      l.out_h = l.out_w = 1;
      l.out_c = l.cout;
    }
    h = l.out_h;
    w = l.out_w;
    c = l.out_c;
    if (uint64_t(h) * w * c > (uint64_t(1) << 24))
      return fail(err, key + ": activation larger than 2^24 values");
    m.layers.push_back(l);
  }
  for (const auto& kv : wf.meta) {
    if (kv.first.rfind("layer.", 0) == 0) {
      int idx = -1;
      if (!parse_int(kv.first.substr(6), &idx) || idx < 0 || idx >= n_layers)
        return fail(err, "metadata '" + kv.first + "' names no layer (layers=" +
                             std::to_string(n_layers) + ")");
    }
  }
  const LayerSpec& head = m.layers.back();
  if (head.kind != LayerSpec::kFc) return fail(err, "the last layer (head) must be fc");
  if (head.relu) return fail(err, "the head layer must have act=none");
  if (head.cout != m.head_outputs())
    return fail(err, "head has out=" + std::to_string(head.cout) + ", but shape_dim + classes + pose = " +
                         std::to_string(m.shape_dim) + " + " + std::to_string(m.classes.size()) +
                         " + " + std::to_string(m.pose_outputs()) + " = " +
                         std::to_string(m.head_outputs()));

  for (int i = 0; i < n_layers; ++i) {
    const LayerSpec& l = m.layers[i];
    std::string p = "layer." + std::to_string(i);
    std::vector<uint32_t> ws;
    if (l.kind == LayerSpec::kConv)
      ws = {uint32_t(l.k), uint32_t(l.k), uint32_t(l.cin), uint32_t(l.cout)};
    else
      ws = {uint32_t(l.cin), uint32_t(l.cout)};
    if (!expect_tensor(wf, p + ".weight", DType::kF32, ws, err)) return false;
    if (!expect_tensor(wf, p + ".bias", DType::kF32, {uint32_t(l.cout)}, err)) return false;
  }
  uint32_t nvox = uint32_t(m.grid) * m.grid * m.grid;
  if (!expect_tensor(wf, "subspace.basis", DType::kS8, {uint32_t(m.shape_dim), nvox}, err))
    return false;
  if (!expect_tensor(wf, "subspace.scale", DType::kF32, {uint32_t(m.shape_dim)}, err))
    return false;
  m.has_mean = wf.find("subspace.mean") != nullptr;
  if (m.has_mean && !expect_tensor(wf, "subspace.mean", DType::kF32, {nvox}, err)) return false;
  // The optional shape library: both tensors or neither; one class index of
  // the model per exemplar.
  const Tensor* lib_bits = wf.find("library.bits");
  const Tensor* lib_class = wf.find("library.class");
  if ((lib_bits == nullptr) != (lib_class == nullptr))
    return fail(err, "tensors 'library.bits' and 'library.class' come together");
  if (lib_class != nullptr) {
    if (lib_class->ndim != 1 || lib_class->shape[0] < 1 || lib_class->shape[0] > 65535)
      return fail(err, "tensor 'library.class' must be [count], 1 <= count <= 65535");
    const uint32_t count = lib_class->shape[0];
    const uint32_t bytes = (nvox + 7) / 8;
    if (!expect_tensor(wf, "library.class", DType::kS8, {count}, err)) return false;
    if (!expect_tensor(wf, "library.bits", DType::kS8, {count, bytes}, err)) return false;
    const int8_t* c = lib_class->s8();
    for (uint32_t i = 0; i < count; ++i)
      if (c[i] < 0 || int(c[i]) >= int(m.classes.size()))
        return fail(err, "tensor 'library.class': exemplar " + std::to_string(i) + " has no class of the model");
    m.library_count = int(count);
  }
  // Only the tensors the format lists for this graph (docs/weights-format.md).
  for (const auto& t : wf.tensors) {
    bool listed = t.name == "subspace.basis" || t.name == "subspace.scale" ||
                  t.name == "subspace.mean" || t.name == "library.bits" || t.name == "library.class";
    for (int i = 0; i < n_layers && !listed; ++i) {
      const std::string p = "layer." + std::to_string(i);
      listed = t.name == p + ".weight" || t.name == p + ".bias";
    }
    if (!listed)
      return fail(err, "unknown tensor '" + t.name + "' (docs/weights-format.md lists layer.<i>.weight, "
                       "layer.<i>.bias for i < layers, subspace.basis, subspace.scale, subspace.mean, library.bits, "
                       "library.class)");
  }
  for (const auto& t : wf.tensors) {
    if (t.dtype != DType::kF32) continue;
    const float* f = t.f32();
    for (std::size_t j = 0; j < t.numel(); ++j) {
      if (!std::isfinite(f[j])) return fail(err, "tensor '" + t.name + "' holds NaN or Inf");
    }
  }
  *out = m;
  return true;
}

void set_model_meta(const ModelSpec& m, WeightsFile* wf) {
  wf->set("format", "hbeo-weights");
  wf->set("head", m.mdn ? "mdn" : "regression");
  std::string cls;
  for (std::size_t i = 0; i < m.classes.size(); ++i) cls += (i ? "," : "") + m.classes[i];
  wf->set("classes", cls);
  if (m.no_pose_classes != 0) {
    std::string pc;
    for (std::size_t i = 0; i < m.classes.size(); ++i)
      if (!(m.no_pose_classes >> i & 1u)) pc += (pc.empty() ? "" : ",") + m.classes[i];
    wf->set("pose_classes", pc);
  }
  wf->set("input", std::to_string(m.input));
  wf->set("adapter.margin", format_float(m.adapter_margin));
  wf->set("adapter.background", format_float(m.adapter_background));
  wf->set("grid", std::to_string(m.grid));
  wf->set("shape_dim", std::to_string(m.shape_dim));
  wf->set("shape_threshold", format_float(m.shape_threshold));
  if (m.mdn) {
    wf->set("mdn.components", std::to_string(m.mdn_k));
    wf->set("mdn.var_eps", format_float(m.mdn_var_eps));
  }
  wf->set("layers", std::to_string(m.layers.size()));
  for (std::size_t i = 0; i < m.layers.size(); ++i)
    wf->set("layer." + std::to_string(i), format_layer(m.layers[i]));
}

std::string format_float(float v) {
  char buf[64];
  for (int prec = 1; prec <= 9; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, double(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace hbeo::codegen
