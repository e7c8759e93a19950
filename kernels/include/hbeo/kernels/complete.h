// Shape completion from the observation (the Bayesian Eigenobjects idea on
// the model's shape subspace): at a candidate pose, the crop's depth is
// back-projected into the canonical grid, every voxel labelled occupied,
// free or unknown, and the shape coefficients solved by regularised least
// squares over the known voxels only:
//
//   o = argmin  sum_known (m_v + W_v o - y_v)^2 + lambda |o - o_prior|^2
//
// W the model's int8 basis times its scales, m its mean (decode.h), y = 1 for
// an occupied label and 0 for a free one. The fit residual is a pose signal
// (a pose whose observation no shape of the subspace explains fits badly).
//
// Grid: the labels are made on the fine grid (g^3, raycast.h's frame); the
// solve runs on the coarse grid (g/2)^3, each block the mean of its 2x2x2
// fine voxels (basis and mean averaged), weighted by how many of its fine
// voxels are known: block b contributes n_known_b (p_b - t_b)^2 with p_b the
// block's mean prediction. The Gram matrix of the whole coarse grid is built
// once per model (complete_gram); a candidate subtracts the blocks with
// unknown fine voxels and adds its occupied ones, so its cost is in the
// blocks at and behind the observed surface only.
//
// Labels (dz = distance of the voxel centre behind the observed surface, in
// fine voxels; the observed surface z = align.z0 + depth * align.side):
//   outside the crop, or on a background pixel       -> free
//   background pixel 8-adjacent to a mask pixel       -> unknown
//   mask pixel: dz < -0.5 free; 0.25 <= dz <= 1.5 occupied; else unknown
//
// Plain scalar float ops in a fixed order, no FMA (the model Gram in double,
// rounded once): the same bits on every build. The solves and the labels
// with a scratch run the dispatched kernels (isa.h: batched rank-n updates
// of the Gram in register tiles, vectorised block sums and labels); the
// *_ref entry points are the scalar reference they are tested against, bit
// for bit.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"

namespace hbeo::kernels {

constexpr int kCompleteMaxDim = 64;  // shape dimension bound (d)
constexpr int kCompletePacked = kCompleteMaxDim * (kCompleteMaxDim + 1) / 2;

// The model's subspace: basis [d][g^3] int8, scale [d], mean [g^3] or null.
struct CompleteModel {
  int g = 0, d = 0;
  const int8_t* basis = nullptr;
  const float* scale = nullptr;
  const float* mean = nullptr;
};

// The whole coarse grid's sums, 8 fine voxels per block: G = sum 8 Wb^T Wb
// (upper triangle packed by rows: (j, k >= j)), h = sum 8 m_b Wb, c = sum 8 m_b^2.
struct CompleteGram {
  int d = 0, gc = 0;
  float G[kCompletePacked];
  float h[kCompleteMaxDim];
  float c = 0;
};

// g even in 4..kMaxGrid, d in 1..kCompleteMaxDim, basis and scale non-null.
// scratch: complete_gram_scratch_bytes() bytes, 8-aligned (the sums are kept
// in double there, then rounded once; a caller's buffer, not the stack).
Status complete_gram(const CompleteModel& m, CompleteGram* out, void* scratch);
constexpr std::size_t complete_gram_scratch_bytes() {
  return sizeof(double) * (kCompleteMaxDim * kCompleteMaxDim + kCompleteMaxDim);
}

// How crop pixels map to the camera: pixel (u, v) looks at camera x, y =
// center + ((u + 0.5) / size - 0.5, (v + 0.5) / size - 0.5) * side (a
// raycast_ortho_fitted fit); its observed surface is at camera
// z = z0 + crop_depth * side.
struct CompleteAlign {
  float center[2];
  float side;
  float z0;
};

// The alignment of a candidate's render: z0 = zmin - med * side, zmin the
// render's nearest hit and med the (n/2)-th smallest of crop_depth -
// (depth - zmin) / side over the pixels both silhouettes cover (as the depth
// residual aligns them). depth: the render's raw camera z. scratch: size^2
// floats. kEmptyMask when no pixel is covered by both.
Status complete_align(const float* crop_depth, const uint8_t* crop_mask, const uint8_t* silhouette,
                      const float* depth, int size, const OrthoFit& fit, float* scratch,
                      CompleteAlign* out);

// Pixel classes of the crop, once per input: 1 mask, 2 background next to
// the mask (8-neighbourhood), 0 other background.
void complete_pixel_classes(const uint8_t* crop_mask, int size, uint8_t* classes);

// Per coarse block (gc^3, x fastest): how many of its fine voxels are
// occupied, free (the rest unknown). R: p_cam = R p_obj.
struct CompleteLabels {
  uint8_t* n_occ = nullptr;   // gc^3
  uint8_t* n_free = nullptr;  // gc^3
  int occupied = 0, free = 0, unknown = 0;  // fine voxel counts
};
Status complete_label(const float* crop_depth, const uint8_t* classes, int size, int g,
                      const float R[9], const CompleteAlign& align, CompleteLabels* out);
// The same labels through the dispatched kernel: scratch (size^2 floats, or
// null for the reference's walk) holds the crop's observed surface per
// pixel for this alignment, so a voxel costs one table read. R must be a
// rotation (finite); other arguments as above.
Status complete_label(const float* crop_depth, const uint8_t* classes, int size, int g,
                      const float R[9], const CompleteAlign& align, CompleteLabels* out,
                      float* scratch);
// The scalar reference of both (what complete_label without a scratch runs).
Status complete_label_ref(const float* crop_depth, const uint8_t* classes, int size, int g,
                          const float R[9], const CompleteAlign& align, CompleteLabels* out);

struct CompleteFit {
  float res_occ = 0;   // mean squared residual over the occupied labels
  float res_free = 0;  // mean squared residual over the free labels
  float res_known = 0; // mean squared residual over all known labels
  float residual = 0;  // 0.5 (res_occ + res_free): free space does not outvote the surface
};

// The sums a solve builds from its labels (complete_solve_next keeps them
// between calls): 2 d^2 + 3 d + 3 floats.
constexpr std::size_t complete_state_floats(int d) {
  return std::size_t(2) * std::size_t(d) * std::size_t(d) + std::size_t(3) * std::size_t(d) + 3;
}
// One line of coarse blocks' basis rows and means (the largest grid's).
constexpr std::size_t complete_line_floats(int d) {
  return std::size_t(kMaxGrid / 2) * (std::size_t(d) + 1);
}
// The line of blocks, the factor and vectors of one solve.
constexpr std::size_t complete_work_floats(int d) {
  return complete_line_floats(d) + std::size_t(d) * std::size_t(d) + std::size_t(5) * std::size_t(d);
}
// Workspace of complete_solve, in floats.
constexpr std::size_t complete_solve_scratch_floats(int d) {
  return complete_state_floats(d) + complete_work_floats(d);
}

// The solve for one candidate's labels. prior: d coefficients (the
// network's); lambda > 0. coeff (may be null): the completed coefficients.
// kInvalidArgument for bad arguments or a non-positive pivot.
Status complete_solve(const CompleteModel& m, const CompleteGram& gram, const CompleteLabels& lab,
                      const float* prior, float lambda, float* scratch, std::size_t scratch_floats,
                      float* coeff, CompleteFit* out);
// The scalar reference (block by block, one rank-1 update each): the same bits.
Status complete_solve_ref(const CompleteModel& m, const CompleteGram& gram,
                          const CompleteLabels& lab, const float* prior, float lambda,
                          float* scratch, std::size_t scratch_floats, float* coeff,
                          CompleteFit* out);

// The same solve for a sequence of candidates (the Gram reused across
// them): the state holds the previous call's sums and labels, so a call
// only visits the blocks whose counts changed. The first call (valid
// false) starts from the model's Gram, and gives complete_solve's bits;
// later calls depend on the order of the sequence (float sums), which the
// caller fixes. sums: complete_state_floats(d); n_occ / n_free: gc^3 each;
// scratch: complete_work_floats(d).
struct CompleteState {
  float* sums = nullptr;
  uint8_t* n_occ = nullptr;
  uint8_t* n_free = nullptr;
  bool valid = false;
};
Status complete_solve_next(const CompleteModel& m, const CompleteGram& gram,
                           const CompleteLabels& lab, const float* prior, float lambda,
                           CompleteState* state, float* scratch, std::size_t scratch_floats,
                           float* coeff, CompleteFit* out);
// The scalar reference: the same bits, the same state (either may continue
// a sequence the other began).
Status complete_solve_next_ref(const CompleteModel& m, const CompleteGram& gram,
                               const CompleteLabels& lab, const float* prior, float lambda,
                               CompleteState* state, float* scratch, std::size_t scratch_floats,
                               float* coeff, CompleteFit* out);

}  // namespace hbeo::kernels
