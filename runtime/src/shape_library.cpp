// Shape retrieval (shape_library.h): the exemplar whose voxels best overlap
// the decoded shape.
#include "hbeo/shape_library.h"

#include "hbeo/options.h"
#include "runtime_internal.h"

namespace hbeo {

namespace k = hbeo::kernels;

using detail::refuse;

namespace {

constexpr int kMaxRank = kMaxRetrievalCandidates;  // rank_exemplars keeps at most this many

// Row (z, y) of an exemplar: g bits from bit row * g. g is a multiple of 4,
// so a row starts on a byte or half a byte in.
uint64_t exemplar_row(const uint8_t* bits, int g, int row) {
  const std::size_t start = std::size_t(row) * std::size_t(g);
  const uint8_t* b = bits + (start >> 3);
  const int shift = int(start & 7u);  // 0 or 4
  const int n = (shift + g + 7) / 8;  // bytes the row touches
  uint64_t r = 0;
  for (int i = 0; i < n && i < 8; ++i) r |= uint64_t(b[i]) << (8 * i);
  r >>= shift;
  if (n > 8) r |= uint64_t(b[8]) << (64 - shift);
  return g == 64 ? r : r & ((uint64_t{1} << g) - 1u);
}

}  // namespace

Status validate_shape_library(const ShapeLibrary* lib, const ModelDesc& m, const char** why) {
  const char* unused = nullptr;
  if (why == nullptr) why = &unused;
  if (lib == nullptr) return refuse(why, "shape library: null");
  if (lib->grid != m.grid) return refuse(why, "shape library: its grid is not the model's");
  if (lib->count < 1) return refuse(why, "shape library: no exemplar");
  if (lib->classes == nullptr || lib->bits == nullptr) return refuse(why, "shape library: null array");
  for (int i = 0; i < lib->count; ++i)
    if (lib->classes[i] >= m.n_classes) return refuse(why, "shape library: a class index out of the model's range");
  return Status::kOk;
}

int rank_exemplars(const ShapeLibrary& lib, const k::VoxelGrid& shape, int cls, int max_n, int* idx, float* iou) {
  const int g = lib.grid;
  const std::size_t stride = std::size_t(shape_library_bytes(g));
  int n = 0;
  uint32_t num[kMaxRank], den[kMaxRank];  // each kept IoU as the fraction num / den
  if (max_n > kMaxRank) max_n = kMaxRank;
  for (int e = 0; e < lib.count && max_n > 0; ++e) {
    if (lib.classes[e] != cls) continue;
    const uint8_t* bits = lib.bits + std::size_t(e) * stride;
    uint32_t in = 0, un = 0;
    for (int row = 0; row < g * g; ++row) {
      const uint64_t a = shape.rows[row], b = exemplar_row(bits, g, row);
      in += uint32_t(__builtin_popcountll(a & b));
      un += uint32_t(__builtin_popcountll(a | b));
    }
    if (in == 0) continue;
    // Exact comparisons of in / un against the kept fractions (64-bit
    // products); strictly higher moves up, so the lower index wins ties.
    auto higher = [&](int j) { return uint64_t(in) * den[j] > uint64_t(num[j]) * un; };
    if (n == max_n && !higher(n - 1)) continue;
    int j = n < max_n ? n++ : max_n - 1;
    while (j > 0 && higher(j - 1)) {
      num[j] = num[j - 1];
      den[j] = den[j - 1];
      idx[j] = idx[j - 1];
      --j;
    }
    num[j] = in;
    den[j] = un;
    idx[j] = e;
  }
  if (iou != nullptr)
    for (int j = 0; j < n; ++j) iou[j] = float(num[j]) / float(den[j]);
  return n;
}

Status exemplar_grid(const ShapeLibrary& lib, int index, k::VoxelGrid* out) {
  if (out == nullptr || lib.bits == nullptr || index < 0 || index >= lib.count) return Status::kInvalidArgument;
  return k::voxel_grid_build_bits(lib.bits + std::size_t(index) * std::size_t(shape_library_bytes(lib.grid)),
                                  lib.grid, out);
}

void shape_library_pack(const uint8_t* occ, int g, uint8_t* out) {
  const int bytes = shape_library_bytes(g);
  for (int i = 0; i < bytes; ++i) out[i] = 0;
  const std::size_t n = std::size_t(g) * std::size_t(g) * std::size_t(g);
  for (std::size_t v = 0; v < n; ++v)
    if (occ[v] != 0) out[v >> 3] = uint8_t(out[v >> 3] | (1u << (v & 7u)));
}

}  // namespace hbeo
