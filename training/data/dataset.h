// The binary dataset written by `hbeo-data build` and read by `hbeo-train`.
// Little-endian, versioned, checksummed; byte-identical for the same manifest,
// meshes and seed. Host only.
//
//   offset 0  char[8]  magic "HBEODS01"
//             u32      version (= 1)
//             u32      crop            (network crop edge, e.g. 64)
//             u32      grid            (voxel grid edge, e.g. 32)
//             u32      num_classes
//             u32      num_objects
//             u32      num_views
//             u64      seed
//             f32      adapter_margin, adapter_background
//   then      num_classes x char[32]   class names (NUL padded)
//   then      num_objects x Object     (see below, fixed size for a grid)
//   then      num_views   x View       (fixed size for a crop)
//   then      u64      FNV-1a 64 of every byte before it
//
// Object: char name[64]; u32 class_id; u32 split (0 train, 1 val, 2 test);
//         u32 source (0 real mesh, 1 procedural); f32 metric_size[3] (metres,
//         x/y/z extents in the canonical frame); u8 voxels[grid^3 / 8]
//         (solid occupancy, bit (x + g*(y + g*z)) at byte i/8, bit i%8).
// View:   u32 object; f32 axis_angle[3] (pose R, object -> camera, |r|<=pi);
//         u16 depth[crop*crop]: the adapter's crop value x stored as
//         round((x + 1) * 16384) clamped to [0, 65535]; background (x = -1)
//         is stored as 0, so mask = (depth != 0).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hbeo::data {

constexpr char kDatasetMagic[9] = "HBEODS01";
constexpr uint32_t kDatasetVersion = 1;

enum class Split : uint32_t { kTrain = 0, kVal = 1, kTest = 2 };
enum class Source : uint32_t { kReal = 0, kProcedural = 1 };
// "train", "val", "test" (the manifest's spelling); parse_split is false for
// anything else.
const char* split_name(Split s);
bool parse_split(const std::string& name, Split* s);

struct Object {
  std::string name;
  uint32_t class_id = 0;
  Split split = Split::kTrain;
  Source source = Source::kReal;
  float metric_size[3] = {0, 0, 0};
  std::vector<uint8_t> voxels;  // grid^3 / 8 bytes, packed as above
  bool voxel(int g, int x, int y, int z) const {
    const int i = x + g * (y + g * z);
    return (voxels[i >> 3] >> (i & 7)) & 1;
  }
};

struct View {
  uint32_t object = 0;
  float axis_angle[3] = {0, 0, 0};
  std::vector<uint16_t> depth;  // crop*crop
};

inline float decode_depth(uint16_t q) { return q == 0 ? -1.0f : q / 16384.0f - 1.0f; }
uint16_t encode_depth(float x);

struct Dataset {
  uint32_t crop = 64, grid = 32;
  uint64_t seed = 0;
  float adapter_margin = 0.1f, adapter_background = -1.0f;
  std::vector<std::string> classes;
  std::vector<Object> objects;
  std::vector<View> views;
};

// Both return false and set *error (one line, names the file) on failure:
// unreadable file, bad magic, version, truncation, checksum mismatch.
bool write_dataset(const std::string& path, const Dataset& ds, std::string* error);
bool read_dataset(const std::string& path, Dataset* ds, std::string* error);

// Keeps the objects of the classes named in keep (each a class of ds, named
// once) and their views, in the file's order: ds->classes becomes keep, the
// objects' class ids are remapped to it, the views' object indices
// renumbered. The training side's class selection (hbeo-train fit
// --classes); false with *error on an unknown, repeated or empty selection.
bool select_classes(Dataset* ds, const std::vector<std::string>& keep, std::string* error);

// Record sizes of the format above, in bytes.
size_t object_record_bytes(uint32_t grid);
size_t view_record_bytes(uint32_t crop);

// Streams a dataset to disk without holding its views in memory: the header
// (classes, objects, the announced view count) first, then one view at a
// time, then the checksum. Same bytes as write_dataset.
class DatasetWriter {
 public:
  DatasetWriter() = default;
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;
  ~DatasetWriter();
  // header.views is ignored; num_views views must follow.
  bool open(const std::string& path, const Dataset& header, uint32_t num_views,
            std::string* error);
  bool add_view(const View& v, std::string* error);
  bool close(std::string* error);

 private:
  bool emit(const uint8_t* p, size_t n, std::string* error);
  void* f_ = nullptr;
  std::string path_;
  uint32_t crop_ = 0, grid_ = 0, num_objects_ = 0;
  uint32_t expected_views_ = 0, written_views_ = 0;
  uint64_t hash_ = 0;
};

}  // namespace hbeo::data
