#include "dataset.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace hbeo::data {
namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ull;
constexpr uint64_t kFnvPrime = 1099511628211ull;

uint64_t fnv1a(uint64_t h, const uint8_t* p, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= kFnvPrime;
  }
  return h;
}

// Little-endian byte sink that hashes everything it writes.
struct Sink {
  std::vector<uint8_t> buf;
  void u8s(const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    buf.insert(buf.end(), b, b + n);
  }
  void u16(uint16_t v) { uint8_t b[2] = {uint8_t(v), uint8_t(v >> 8)}; u8s(b, 2); }
  void u32(uint32_t v) {
    uint8_t b[4];
    for (int i = 0; i < 4; ++i) b[i] = uint8_t(v >> (8 * i));
    u8s(b, 4);
  }
  void u64(uint64_t v) {
    uint8_t b[8];
    for (int i = 0; i < 8; ++i) b[i] = uint8_t(v >> (8 * i));
    u8s(b, 8);
  }
  void f32(float f) { uint32_t v; std::memcpy(&v, &f, 4); u32(v); }
  void name(const std::string& s, size_t n) {
    std::vector<uint8_t> b(n, 0);
    std::memcpy(b.data(), s.data(), std::min(s.size(), n - 1));
    u8s(b.data(), n);
  }
};

struct Reader {
  const uint8_t* p;
  size_t n, at = 0;
  bool need(size_t k) const { return at + k <= n; }
  uint16_t u16() { uint16_t v = uint16_t(p[at] | (p[at + 1] << 8)); at += 2; return v; }
  uint32_t u32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(p[at + i]) << (8 * i);
    at += 4;
    return v;
  }
  uint64_t u64() {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(p[at + i]) << (8 * i);
    at += 8;
    return v;
  }
  float f32() { uint32_t v = u32(); float f; std::memcpy(&f, &v, 4); return f; }
  std::string name(size_t k) {
    const char* c = reinterpret_cast<const char*>(p + at);
    size_t len = 0;
    while (len < k && c[len]) ++len;
    at += k;
    return std::string(c, len);
  }
};

constexpr size_t kHeaderBytes = 8 + 4 * 6 + 8 + 4 * 2;

}  // namespace

uint16_t encode_depth(float x) {
  if (!(x > -1.0f)) return 0;  // background and NaN
  const double q = std::floor((double(x) + 1.0) * 16384.0 + 0.5);
  if (q < 1.0) return 1;  // a masked pixel never collides with background
  if (q > 65535.0) return 65535;
  return uint16_t(q);
}

const char* split_name(Split s) {
  switch (s) {
    case Split::kTrain: return "train";
    case Split::kVal: return "val";
    case Split::kTest: return "test";
  }
  return "?";
}

bool parse_split(const std::string& name, Split* s) {
  for (Split k : {Split::kTrain, Split::kVal, Split::kTest})
    if (name == split_name(k)) {
      *s = k;
      return true;
    }
  return false;
}

bool select_classes(Dataset* ds, const std::vector<std::string>& keep, std::string* error) {
  if (keep.empty()) {
    *error = "class selection: no class named";
    return false;
  }
  std::vector<int> new_id(ds->classes.size(), -1);
  for (size_t k = 0; k < keep.size(); ++k) {
    size_t c = 0;
    while (c < ds->classes.size() && ds->classes[c] != keep[k]) ++c;
    if (c == ds->classes.size()) {
      std::string have;
      for (const auto& n : ds->classes) have += (have.empty() ? "" : ", ") + n;
      *error = "class selection: '" + keep[k] + "' is not a class of the dataset (" + have + ")";
      return false;
    }
    if (new_id[c] >= 0) {
      *error = "class selection: '" + keep[k] + "' named twice";
      return false;
    }
    new_id[c] = int(k);
  }
  std::vector<int64_t> new_obj(ds->objects.size(), -1);
  std::vector<Object> objects;
  for (size_t i = 0; i < ds->objects.size(); ++i) {
    Object& o = ds->objects[i];
    if (o.class_id >= new_id.size() || new_id[o.class_id] < 0) continue;
    o.class_id = uint32_t(new_id[o.class_id]);
    new_obj[i] = int64_t(objects.size());
    objects.push_back(std::move(o));
  }
  size_t w = 0;
  for (size_t i = 0; i < ds->views.size(); ++i) {
    View& v = ds->views[i];
    if (v.object >= new_obj.size() || new_obj[v.object] < 0) continue;
    v.object = uint32_t(new_obj[v.object]);
    if (w != i) ds->views[w] = std::move(v);
    ++w;
  }
  ds->views.resize(w);
  ds->objects = std::move(objects);
  ds->classes = keep;
  return true;
}

size_t object_record_bytes(uint32_t grid) { return 64 + 4 * 3 + 12 + (size_t(grid) * grid * grid + 7) / 8; }
size_t view_record_bytes(uint32_t crop) { return 4 + 12 + 2 * size_t(crop) * crop; }

// ---- streaming writer ------------------------------------------------------

DatasetWriter::~DatasetWriter() {
  if (f_) std::fclose(static_cast<FILE*>(f_));
}

bool DatasetWriter::open(const std::string& path, const Dataset& header,
                         uint32_t num_views, std::string* error) {
  path_ = path;
  crop_ = header.crop;
  grid_ = header.grid;
  expected_views_ = num_views;
  written_views_ = 0;
  hash_ = kFnvOffset;
  if (header.grid == 0 || header.grid > 256 || header.crop == 0 || header.crop > 1024) {
    *error = path + ": bad grid or crop size";
    return false;
  }
  const size_t vbytes = (size_t(grid_) * grid_ * grid_ + 7) / 8;
  for (const Object& o : header.objects) {
    if (o.voxels.size() != vbytes || o.class_id >= header.classes.size()) {
      *error = path + ": object '" + o.name + "' has a bad voxel size or class id";
      return false;
    }
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    *error = path + ": cannot open for writing";
    return false;
  }
  f_ = f;
  Sink s;
  s.u8s(kDatasetMagic, 8);
  s.u32(kDatasetVersion);
  s.u32(header.crop);
  s.u32(header.grid);
  s.u32(uint32_t(header.classes.size()));
  s.u32(uint32_t(header.objects.size()));
  s.u32(num_views);
  s.u64(header.seed);
  s.f32(header.adapter_margin);
  s.f32(header.adapter_background);
  for (const std::string& c : header.classes) s.name(c, 32);
  for (const Object& o : header.objects) {
    s.name(o.name, 64);
    s.u32(o.class_id);
    s.u32(uint32_t(o.split));
    s.u32(uint32_t(o.source));
    for (float m : o.metric_size) s.f32(m);
    s.u8s(o.voxels.data(), o.voxels.size());
  }
  num_objects_ = uint32_t(header.objects.size());
  return emit(s.buf.data(), s.buf.size(), error);
}

bool DatasetWriter::emit(const uint8_t* p, size_t n, std::string* error) {
  hash_ = fnv1a(hash_, p, n);
  if (std::fwrite(p, 1, n, static_cast<FILE*>(f_)) != n) {
    *error = path_ + ": write failed (disk full?)";
    return false;
  }
  return true;
}

bool DatasetWriter::add_view(const View& v, std::string* error) {
  if (!f_) { *error = path_ + ": writer not open"; return false; }
  if (written_views_ >= expected_views_) { *error = path_ + ": more views than announced"; return false; }
  if (v.depth.size() != size_t(crop_) * crop_ || v.object >= num_objects_) {
    *error = path_ + ": view has a bad depth size or object index";
    return false;
  }
  Sink s;
  s.buf.reserve(view_record_bytes(crop_));
  s.u32(v.object);
  for (float a : v.axis_angle) s.f32(a);
  for (uint16_t d : v.depth) s.u16(d);
  ++written_views_;
  return emit(s.buf.data(), s.buf.size(), error);
}

bool DatasetWriter::close(std::string* error) {
  if (!f_) { *error = path_ + ": writer not open"; return false; }
  if (written_views_ != expected_views_) {
    *error = path_ + ": " + std::to_string(written_views_) + " views written, " +
             std::to_string(expected_views_) + " announced";
    return false;
  }
  Sink s;
  s.u64(hash_);
  FILE* f = static_cast<FILE*>(f_);
  bool ok = std::fwrite(s.buf.data(), 1, 8, f) == 8;
  ok = (std::fclose(f) == 0) && ok;
  f_ = nullptr;
  if (!ok) *error = path_ + ": write failed (disk full?)";
  return ok;
}

bool write_dataset(const std::string& path, const Dataset& ds, std::string* error) {
  DatasetWriter w;
  if (!w.open(path, ds, uint32_t(ds.views.size()), error)) return false;
  for (const View& v : ds.views)
    if (!w.add_view(v, error)) return false;
  return w.close(error);
}

bool read_dataset(const std::string& path, Dataset* ds, std::string* error) {
  // Streams record by record, hashing as it goes: peak memory is the parsed
  // dataset, not the file plus the parsed copy.
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open for reading";
    return false;
  }
  in.seekg(0, std::ios::end);
  const uint64_t file_size = uint64_t(in.tellg());
  in.seekg(0, std::ios::beg);
  uint64_t hash = kFnvOffset;
  std::vector<uint8_t> buf;
  auto take = [&](size_t n) {
    buf.resize(n);
    in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(n));
    if (size_t(in.gcount()) != n) return false;
    hash = fnv1a(hash, buf.data(), n);
    return true;
  };
  if (file_size < kHeaderBytes || !take(kHeaderBytes)) {
    *error = path + ": truncated header (" + std::to_string(file_size) + " bytes)";
    return false;
  }
  if (std::memcmp(buf.data(), kDatasetMagic, 8) != 0) {
    *error = path + ": bad magic (not an hbeo dataset)";
    return false;
  }
  Reader s{buf.data(), buf.size(), 8};
  const uint32_t version = s.u32();
  if (version != kDatasetVersion) {
    *error = path + ": unsupported version " + std::to_string(version);
    return false;
  }
  Dataset d;
  d.crop = s.u32();
  d.grid = s.u32();
  const uint32_t nc = s.u32(), no = s.u32(), nv = s.u32();
  d.seed = s.u64();
  d.adapter_margin = s.f32();
  d.adapter_background = s.f32();
  if (d.grid == 0 || d.grid > 256 || d.crop == 0 || d.crop > 1024 || nc > 4096) {
    *error = path + ": corrupt header (grid " + std::to_string(d.grid) + ", crop " +
             std::to_string(d.crop) + ")";
    return false;
  }
  const uint64_t expect = kHeaderBytes + uint64_t(nc) * 32 + uint64_t(no) * object_record_bytes(d.grid) +
                          uint64_t(nv) * view_record_bytes(d.crop) + 8;
  if (file_size != expect) {
    *error = path + ": " + (file_size < expect ? "truncated" : "trailing bytes") + " (" +
             std::to_string(file_size) + " bytes, header says " + std::to_string(expect) + ")";
    return false;
  }
  take(size_t(nc) * 32);
  s = Reader{buf.data(), buf.size()};
  for (uint32_t i = 0; i < nc; ++i) d.classes.push_back(s.name(32));
  const size_t vbytes = (size_t(d.grid) * d.grid * d.grid + 7) / 8;
  d.objects.resize(no);
  std::string bad;
  for (Object& o : d.objects) {
    take(object_record_bytes(d.grid));
    s = Reader{buf.data(), buf.size()};
    o.name = s.name(64);
    o.class_id = s.u32();
    const uint32_t split = s.u32(), source = s.u32();
    if (bad.empty() && (o.class_id >= nc || split > 2 || source > 1))
      bad = path + ": object '" + o.name + "' has a bad class, split or source";
    o.split = Split(split > 2 ? 0 : split);
    o.source = Source(source > 1 ? 0 : source);
    for (float& m : o.metric_size) m = s.f32();
    o.voxels.assign(buf.data() + s.at, buf.data() + s.at + vbytes);
  }
  d.views.resize(nv);
  const size_t np = size_t(d.crop) * d.crop;
  for (View& v : d.views) {
    take(view_record_bytes(d.crop));
    s = Reader{buf.data(), buf.size()};
    v.object = s.u32();
    if (bad.empty() && v.object >= no)
      bad = path + ": view refers to object " + std::to_string(v.object) + " of " + std::to_string(no);
    for (float& a : v.axis_angle) a = s.f32();
    v.depth.resize(np);
    for (size_t i = 0; i < np; ++i) v.depth[i] = s.u16();
  }
  const uint64_t want = hash;
  buf.resize(8);
  in.read(reinterpret_cast<char*>(buf.data()), 8);
  if (in.gcount() != 8) {
    *error = path + ": truncated (read error)";
    return false;
  }
  s = Reader{buf.data(), buf.size()};
  if (s.u64() != want) {
    *error = path + ": checksum mismatch (file corrupted)";
    return false;
  }
  if (!bad.empty()) {  // checksummed yet inconsistent: written by a broken writer
    *error = bad;
    return false;
  }
  *ds = std::move(d);
  return true;
}

}  // namespace hbeo::data
