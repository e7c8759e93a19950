// The one dispatch point of every kernel family (XNNPACK "configs" style):
// the ISA list of this build, the table of kernels chosen from it once, and
// the families' dispatching entry points, which call through that table.
//
// Rule, the same for every family: a variant that this build does not
// compile (another architecture's file) or that a family does not have is
// absent from its ISA's row; the row below it then supplies that kernel, down
// to the scalar reference, which is complete. Adding an ISA: its traits in
// simd/<isa>.h, the variants it has as <family>/<family>__<isa>.cpp, one row
// below (and its enum value in isa.h, its file suffix in kernels/CMakeLists.txt).
#include <cstdlib>
#include <cstring>

#include "complete/complete_internal.h"
#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/sdf.h"
#include "raycast/raycast_internal.h"
#include "sdf/sdf_internal.h"

namespace hbeo::kernels {
namespace {

// One slot per dispatched kernel; null: "this ISA has none, use the next".
struct KernelTable {
  void (*conv2d_f32)(const Conv2dShape&, const float*, const float*,
                     const float*, Act, float*);
  void (*fc_f32)(int, int, const float*, const float*, const float*, Act,
                 float*);
  void (*decode_s8_f32)(int, int, const int8_t*, const float*, const float*,
                        const float*, float*);
  Status (*sdf_f32_u8)(const uint8_t*, int, int, float*, void*, std::size_t);
  float (*sdf_error_frobenius)(const float*, const float*, int);
  raycast_detail::OrthoSpanFn raycast_ortho_span;
  raycast_detail::ProjectedBoxFn raycast_projected_box;
  raycast_detail::PinholeSpanFn raycast_pinhole_span;
  void (*complete_rank_update)(int, int, const float*, const float*, const uint8_t*, float*);
  void (*complete_block_line)(const CompleteModel&, int, int, float*, float*);
  Status (*complete_label)(const float*, const uint8_t*, int, int, const float*,
                           const CompleteAlign&, CompleteLabels*, float*);
};

void fill_missing(KernelTable& t, const KernelTable& from) {
  if (t.conv2d_f32 == nullptr) t.conv2d_f32 = from.conv2d_f32;
  if (t.fc_f32 == nullptr) t.fc_f32 = from.fc_f32;
  if (t.decode_s8_f32 == nullptr) t.decode_s8_f32 = from.decode_s8_f32;
  if (t.sdf_f32_u8 == nullptr) t.sdf_f32_u8 = from.sdf_f32_u8;
  if (t.sdf_error_frobenius == nullptr) t.sdf_error_frobenius = from.sdf_error_frobenius;
  if (t.raycast_ortho_span == nullptr) t.raycast_ortho_span = from.raycast_ortho_span;
  if (t.raycast_projected_box == nullptr) t.raycast_projected_box = from.raycast_projected_box;
  if (t.raycast_pinhole_span == nullptr) t.raycast_pinhole_span = from.raycast_pinhole_span;
  if (t.complete_rank_update == nullptr) t.complete_rank_update = from.complete_rank_update;
  if (t.complete_block_line == nullptr) t.complete_block_line = from.complete_block_line;
  if (t.complete_label == nullptr) t.complete_label = from.complete_label;
}

bool cpu_baseline() { return true; }  // the architecture's baseline ISA

#if defined(HBEO_ARCH_X86)
bool cpu_avx2() {
  __builtin_cpu_init();  // safe even before libgcc's constructor has run
  return __builtin_cpu_supports("avx2");
}
bool cpu_avx512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");
}
#endif

struct IsaRow {
  Isa isa;
  bool (*cpu_has)();
  KernelTable kernels;
};

// The variants of this build, best first; the scalar reference last.
constexpr IsaRow kRows[] = {
#if defined(HBEO_ARCH_X86)
    // The convolution (16 lanes across output channels) and the
    // completion's rank update; the other families have no 16-lane variant
    // (the SDF's row search measured slower at 16 lanes) and take the AVX2
    // row's kernels.
    {Isa::kAvx512, cpu_avx512,
     {conv2d_f32__avx512, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr,
      complete_rank_update__avx512, nullptr, nullptr}},
    {Isa::kAvx2, cpu_avx2,
     {conv2d_f32__avx2, fc_f32__avx2, decode_s8_f32__avx2, sdf_f32_u8__avx2,
      sdf_detail::error_frobenius__avx2, raycast_ortho_span__avx2, raycast_projected_box__avx2,
      raycast_pinhole_span__avx2, complete_rank_update__avx2, complete_block_line__avx2,
      complete_label__avx2}},
    {Isa::kSse2, cpu_baseline,  // x86-64's baseline
     {conv2d_f32__sse2, fc_f32__sse2, decode_s8_f32__sse2, sdf_f32_u8__sse2,
      sdf_detail::error_frobenius__sse2, nullptr, nullptr, nullptr, complete_rank_update__sse2, nullptr,
      nullptr}},
#endif
#if defined(HBEO_ARCH_ARM)
    {Isa::kNeon, cpu_baseline,  // aarch64's baseline
     {conv2d_f32__neon, fc_f32__neon, decode_s8_f32__neon, sdf_f32_u8__neon,
      sdf_detail::error_frobenius__neon, nullptr, nullptr, nullptr, complete_rank_update__neon, nullptr,
      nullptr}},
#endif
    {Isa::kScalar, cpu_baseline,
     {conv2d_f32_ref, fc_f32_ref, decode_s8_f32_ref, sdf_f32_u8_ref,
      sdf_detail::error_frobenius_ref, raycast_detail::ortho_span_scalar,
      raycast_detail::projected_box_scalar, raycast_detail::pinhole_span_scalar, complete_rank_update_ref,
      complete_block_line_ref, complete_label_ref8}},
};
constexpr int kNumRows = int(sizeof(kRows) / sizeof(kRows[0]));

// Row of isa if this build has it and the CPU runs it, else -1.
int row_of(Isa isa) {
  for (int r = 0; r < kNumRows; ++r) {
    if (kRows[r].isa == isa) return kRows[r].cpu_has() ? r : -1;
  }
  return -1;
}

struct Active {
  Isa isa;
  KernelTable kernels;
};

Active select(int row) {
  Active a{kRows[row].isa, {}};
  for (int r = row; r < kNumRows; ++r) {
    if (kRows[r].cpu_has()) fill_missing(a.kernels, kRows[r].kernels);
  }
  return a;
}

Active initial() {
  const char* env = std::getenv("HBEO_ISA");
  if (env != nullptr) {
    const Isa all[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kAvx512, Isa::kNeon};
    for (Isa i : all) {
      const int r = row_of(i);
      if (r >= 0 && std::strcmp(env, isa_name(i)) == 0) return select(r);
    }
  }
  for (int r = 0; r < kNumRows; ++r) {
    if (kRows[r].cpu_has()) return select(r);
  }
  return select(kNumRows - 1);
}

// Chosen on first use (a static initialiser elsewhere may call a kernel).
Active& active() {
  static Active a = initial();
  return a;
}

}  // namespace

bool isa_available(Isa isa) { return row_of(isa) >= 0; }
Isa isa_active() { return active().isa; }

bool isa_force(Isa isa) {
  const int r = row_of(isa);
  if (r < 0) return false;
  active() = select(r);
  return true;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return "scalar";
    case Isa::kSse2: return "sse2";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvx512: return "avx512";
    case Isa::kNeon: return "neon";
  }
  return "unknown";
}

void conv2d_f32(const Conv2dShape& s, const float* in, const float* w,
                const float* bias, Act act, float* out) {
  active().kernels.conv2d_f32(s, in, w, bias, act, out);
}

void fc_f32(int in, int out, const float* x, const float* w, const float* b,
            Act act, float* y) {
  active().kernels.fc_f32(in, out, x, w, b, act, y);
}

void decode_s8_f32(int d, int n_vox, const int8_t* basis, const float* scale,
                   const float* mean, const float* coeff, float* out) {
  active().kernels.decode_s8_f32(d, n_vox, basis, scale, mean, coeff, out);
}

Status sdf_f32_u8(const uint8_t* mask, int w, int h, float* out, void* scratch,
                  std::size_t scratch_len) {
  return active().kernels.sdf_f32_u8(mask, w, h, out, scratch, scratch_len);
}

float sdf_error_frobenius(const float* a, const float* b, int n) {
  return active().kernels.sdf_error_frobenius(a, b, n);
}

void raycast_ortho_span(const raycast_detail::Tracer& T, const raycast_detail::RayDir& D,
                        const float* o0, const float* o1, const float* o2, int n,
                        uint8_t* sil, float* depth) {
  active().kernels.raycast_ortho_span(T, D, o0, o1, o2, n, sil, depth);
}

void raycast_projected_box(const VoxelGrid& grid, const raycast_detail::Box& box,
                           const raycast_detail::CornerTables& Q,
                           raycast_detail::ProjectedBox* out) {
  active().kernels.raycast_projected_box(grid, box, Q, out);
}

void raycast_pinhole_span(const raycast_detail::Tracer& T, const raycast_detail::PinholeRays& P,
                          const float* a, float b, int n, uint8_t* sil, float* depth) {
  active().kernels.raycast_pinhole_span(T, P, a, b, n, sil, depth);
}

void complete_rank_update(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A) {
  active().kernels.complete_rank_update(d, n, AW, W, idx, A);
}

void complete_block_line(const CompleteModel& m, int by, int bz, float* w, float* mean) {
  active().kernels.complete_block_line(m, by, bz, w, mean);
}

Status complete_label(const float* crop_depth, const uint8_t* cls, int size, int g,
                      const float R[9], const CompleteAlign& a, CompleteLabels* out,
                      float* scratch) {
  return active().kernels.complete_label(crop_depth, cls, size, g, R, a, out, scratch);
}

}  // namespace hbeo::kernels
