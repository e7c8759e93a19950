// Which SIMD variant the dispatched kernels run (conv2d_f32, fc_f32,
// decode_s8_f32, sdf_f32_u8, sdf_error_frobenius, the raycaster's span
// kernels, the shape completion's rank update, block sums and labels).
// One dispatch point for
// every family, XNNPACK "configs" style: kernels/src/dispatch.cpp lists the
// variants this architecture builds, best first, and fills one table of
// kernels from the chosen one; a kernel it lacks comes from the next one
// down, the scalar reference (complete) last. All variants are
// bit-identical to the reference, so the choice changes speed only, never
// results.
#pragma once
#include <cstdint>

namespace hbeo::kernels {

enum class Isa : uint8_t { kScalar = 0, kSse2 = 1, kAvx2 = 2, kNeon = 3, kAvx512 = 4 };

// True if this build contains the variant and the CPU can run it.
bool isa_available(Isa isa);
// The variant kernels use now. Starts as the best available one, unless the
// environment variable HBEO_ISA (scalar|sse2|avx2|avx512|neon) names another that is
// available.
Isa isa_active();
// Forces a variant (tests, benchmarks) and refills the table from it.
// Returns false, and changes nothing, when it is unavailable. Not
// thread-safe: call before estimating.
bool isa_force(Isa isa);
const char* isa_name(Isa isa);

}  // namespace hbeo::kernels
