// Shape completion's dispatched inner kernels (complete.h), shared by the
// scalar reference in complete.cpp and the ISA variants (complete__<isa>.cpp).
// Every variant gives the reference's bits: the same float operations per
// element, in the same order; vector lanes only run across independent
// elements (no FMA: -ffp-contract=off for every file, never -mfma).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/complete.h"

namespace hbeo::kernels {

// A rank-n update of the upper triangle (k >= j) of the d x d matrix A (full
// storage, row stride d), one row of W at a time in t order:
//   for t in 0..n: A[j][k] = A[j][k] - AW[t * d + j] * w[k],  w = W + idx[t] * d
// AW[t * d + j] = a_t * w[j], rounded (the caller's; the reference's rank-1
// loop computes the same product per j). The strictly lower triangle is left
// as it is. The reference is complete_rank_update_ref (one rank-1 loop per
// t); the variants keep every element's sequence of operations and tile the
// triangle for registers.
void complete_rank_update(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A);
void complete_rank_update_ref(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A);
void complete_rank_update__sse2(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A);
void complete_rank_update__avx2(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A);
void complete_rank_update__avx512(int d, int n, const float* AW, const float* W,
                                  const uint8_t* idx, float* A);
void complete_rank_update__neon(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                          float* A);

// The averaged basis rows and means of the block row (by, bz): w[bx * d + j]
// = float(sum of the block's 8 int8) * (scale[j] * 0.125f), mean[bx] the mean
// of its 8 fine means (0 without a mean), for bx in 0..g/2.
void complete_block_line(const CompleteModel& m, int by, int bz, float* w, float* mean);
void complete_block_line_ref(const CompleteModel& m, int by, int bz, float* w, float* mean);
// The mean part of complete_block_line: mean[bx] of the block row (by, bz).
void complete_block_line_mean(const CompleteModel& m, int by, int bz, float* mean);
void complete_block_line__avx2(const CompleteModel& m, int by, int bz, float* w, float* mean);

// complete_label's kernel (complete.h); table: null (the reference's direct
// walk) or size^2 floats of scratch for a variant's per-pixel surface table.
Status complete_label_ref8(const float* crop_depth, const uint8_t* cls, int size, int g,
                           const float R[9], const CompleteAlign& a, CompleteLabels* out,
                           float* table);
Status complete_label__avx2(const float* crop_depth, const uint8_t* cls, int size, int g,
                            const float R[9], const CompleteAlign& a, CompleteLabels* out,
                            float* table);

namespace complete_detail {

inline bool finite(float x) { return (x - x) == 0.0f; }

inline bool label_args_ok(const float* crop_depth, const uint8_t* cls, int size, int g,
                          const float* R, const CompleteAlign& a, const CompleteLabels* out) {
  return crop_depth != nullptr && cls != nullptr && R != nullptr && out != nullptr &&
         out->n_occ != nullptr && out->n_free != nullptr && size >= 1 && g >= 4 &&
         g <= kMaxGrid && g % 2 == 0 && finite(a.side) && a.side > 0.0f && finite(a.z0);
}

// The variants' per-pixel surface table: the camera z of the observed
// surface, z0 + crop_depth * side, on a mask pixel (the reference's zs, the
// same operations); +inf on other background (dz = -inf: free, as the
// reference labels it, for any finite voxel z); NaN next to the mask (every
// comparison false: unknown). So a voxel's label needs one table read.
inline void surface_table(const float* crop_depth, const uint8_t* cls, int px,
                          const CompleteAlign& a, float* table) {
  const float nan = __builtin_nanf("");
  const float inf = __builtin_inff();
  for (int p = 0; p < px; ++p) {
    const float zs = a.z0 + crop_depth[p] * a.side;
    table[p] = cls[p] == 1 ? zs : (cls[p] == 2 ? nan : inf);
  }
}

}  // namespace complete_detail
}  // namespace hbeo::kernels
