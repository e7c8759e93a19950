// Counter-based random numbers: Philox4x32-10. Every value is a pure function
// of (seed, stream, index): results do not depend on call order or on how many
// numbers an earlier step drew.
#pragma once
#include <cstdint>

namespace hbeo::kernels {

struct Philox4 { uint32_t v[4]; };

// Philox4x32-10 of counter (c0..c3) under key (k0, k1).
Philox4 philox4x32_10(uint32_t c0, uint32_t c1, uint32_t c2, uint32_t c3,
                      uint32_t k0, uint32_t k1);

// Four raw 32-bit words for (seed, stream, index).
Philox4 rng_bits(uint64_t seed, uint32_t stream, uint64_t index);

// Uniform in [0, 1): top 24 bits of a word times 2^-24.
float rng_uniform01(uint32_t word);

// Two independent standard normals from (seed, stream, index) (Box-Muller
// with detmath functions).
void rng_normal2(uint64_t seed, uint32_t stream, uint64_t index, float out[2]);

// Uniform rotation (Haar measure on SO(3)), Shoemake's method, as a unit
// quaternion (w, x, y, z) with w >= 0.
void rng_uniform_quat(uint64_t seed, uint32_t stream, uint64_t index,
                      float q[4]);

}  // namespace hbeo::kernels
