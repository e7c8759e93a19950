// One dispatch point for every kernel family (XNNPACK-style "configs").
// All variants of a kernel are bit-identical to its scalar reference, so the
// choice changes speed only, never results.
#pragma once
#include <cstdint>

namespace hbeo::kernels {

enum class Isa : uint8_t { kScalar = 0, kSse2 = 1, kAvx2 = 2, kNeon = 3 };

// True if this build contains the variant and the CPU can run it.
bool isa_available(Isa isa);
// The variant kernels use now. Starts as the best available one, unless the
// environment variable HBEO_ISA (scalar|sse2|avx2|neon) names another that is
// available.
Isa isa_active();
// Forces a variant (tests, benchmarks). Returns false, and changes nothing,
// when it is unavailable. Not thread-safe: call before estimating.
bool isa_force(Isa isa);
const char* isa_name(Isa isa);

}  // namespace hbeo::kernels
