// Depth agreement of a candidate's render with the input crop: the pieces
// the verifier's depth term (runtime) and the completion's alignment
// (complete.h) share. Plain scalar code in a fixed order, no allocation;
// the same bits on every build.
//
// A render's depth is normalised as the adapter normalises the crop's:
// relative to its nearest hit, in crop widths (side: object units per crop
// width), normalized_depth() below. Both users compare the two where both
// silhouettes cover, and align the differences at their median.
#pragma once
#include <cstdint>

namespace hbeo::kernels {

// One hit's normalised depth: z relative to the nearest hit z_near, in crop
// widths.
inline float normalized_depth(float z, float z_near, float side) { return (z - z_near) / side; }

// The nearest hit of a render: the least depth[p] over the px pixels with
// silhouette[p] != 0; +inf when there is none.
float render_near_depth(const uint8_t* silhouette, const float* depth, int px);

// diff[i] = crop_depth[p] - normalized_depth(depth[p], z_near, side) for the
// pixels p, ascending, where silhouette[p] and crop_mask[p] are both nonzero;
// returns how many (diff holds px floats).
int depth_differences(const float* crop_depth, const uint8_t* crop_mask, const uint8_t* silhouette,
                      const float* depth, int px, float z_near, float side, float* diff);

// The k-th smallest (0-based) of v[0..n), exactly, in the total order of
// the float bits (-0 below +0; v must hold no NaN), in place: v's storage
// is overwritten (it holds the select's keys). An MSB-first radix select,
// 8 bits a pass over the candidates left, branch-free counting and
// compaction: about 3n + 1 KiB of stack, whatever the values. 0 <= k < n.
float nth_smallest_f32(float* v, int n, int k);

}  // namespace hbeo::kernels
