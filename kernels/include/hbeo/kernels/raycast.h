// Voxel raycaster: renders a G^3 occupancy grid under a rotation R.
// Grid frame: voxel (x,y,z), x fastest, covers [-0.5,0.5]^3 of the object
// frame; voxel centre = ((i + 0.5) / g - 0.5) per axis.
// Camera: +X right, +Y down, looks along +Z (OpenCV). p_cam = R p_obj.
//
// Traversal: each ray is clipped to the occupied voxels' bounding box, then
// walked Amanatides–Woo style over the (y, z) rows; the ray's x span inside a
// row cell is one bit range, so a single AND tests a whole run of voxels and
// the first hit is a count of trailing/leading zeros. Plain scalar float ops
// in a fixed order, no FMA: the same bits on every build.
//
// Exactness against the brute-force references: the fitted box is equal bit
// for bit; silhouettes are equal except for tie pixels, whose ray passes
// within ~1e-5 object units of a voxel face or edge (over the tests' random
// set: about 1 pixel in 10^4, mostly axis-aligned views); depth agrees within
// 1e-4 except where a grazed edge decides which voxel is entered first.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/status.h"

namespace hbeo::kernels {

constexpr int kMaxGrid = 64;         // g must be a multiple of 4, 4..64
constexpr int kBrick = 4;            // empty-space-skipping brick edge
constexpr int kRaycastMaxDim = 1024; // pinhole image bound
constexpr int kRaycastMaxCrop = 256; // fitted ortho crop bound

// Occupancy bits plus a coarse brick level. Fixed size (lives in an arena).
struct VoxelGrid {
  int g = 0;
  // rows[z*g + y], bit x set = voxel (x, y, z) occupied.
  uint64_t rows[kMaxGrid * kMaxGrid];
  // brick_rows[bz*(g/4) + by], bit bx set = some voxel of brick occupied.
  uint64_t brick_rows[(kMaxGrid / kBrick) * (kMaxGrid / kBrick)];
  int occupied = 0;  // number of occupied voxels
};

// occ[(z*g + y)*g + x] != 0 means occupied. g: multiple of 4 in 4..64
// (g > 64 -> kSizeTooLarge, other bad g or null -> kInvalidArgument).
Status voxel_grid_build_u8(const uint8_t* occ, int g, VoxelGrid* out);
// Packed bits: voxel v = (z*g + y)*g + x is bit v % 8 of bits[v / 8]
// ((g^3 + 7) / 8 bytes; hbeo::ShapeLibrary's layout).
Status voxel_grid_build_bits(const uint8_t* bits, int g, VoxelGrid* out);
// values[...] > threshold means occupied (decoded shapes); NaN is empty.
Status voxel_grid_build_f32(const float* values, int g, float threshold,
                            VoxelGrid* out);

// Where a fitted ortho render put the object (object units).
struct OrthoFit {
  float center[2];  // centre of the projected bounding box, camera x/y
  float side;       // side of the square crop = max extent * (1 + 2 margin)
};

// (a) Orthographic render whose square crop is fitted to the silhouette's own
// bounding box with the same rule as the input adapter (adapter.h): pixel
// (u, v) of a size x size image looks at camera (x, y) =
// center + ((u + 0.5) / size - 0.5, (v + 0.5) / size - 0.5) * side.
// silhouette[v*size+u] = 1 where the ray hits an occupied voxel, else 0.
// depth (optional, may be null): camera z of the first hit, object units,
// 0 where there is no hit. Rays are whole lines (camera at -infinity), so z
// may be negative: tell hits from misses by the silhouette. Null depth takes
// the same path without the stores (silhouette-only).
// fit may be null. margin in [0, 16], size in 1..kRaycastMaxCrop.
// Empty grid -> kEmptyMask.
Status raycast_ortho_fitted(const VoxelGrid& grid, const float R[9], int size,
                            float margin, float* depth, uint8_t* silhouette,
                            OrthoFit* fit);

struct Intrinsics {
  float fx, fy, cx, cy;
};

// (b) Pinhole render: p_cam = R (scale * p_obj) + t, metres. Pixel (u, v)
// centre ray through ((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1).
// depth (optional): z_cam of the first hit in metres, 0 for no hit. Only
// points with z_cam >= 0 count. An empty grid renders an empty image (kOk).
// Only pixels inside the projected occupied box are traced.
Status raycast_pinhole(const VoxelGrid& grid, const float R[9],
                       const float t[3], float scale, const Intrinsics& K,
                       int width, int height, float* depth,
                       uint8_t* silhouette);

// Where a pinhole input crop came from (adapter.h AdapterInfo): its nearest
// and mean masked depth and the crop's metric width, metres.
struct PinholeCrop {
  float d_min, d_mean, metric_width;
};

// (c) Perspective render fitted like an input crop of a pinhole camera: the
// shape seen through the crop's virtual camera (looking through the crop
// centre) from the distance the input's depth gives. The orthographic fit of
// (a) for the same R fixes the scale k = metric_width / fit.side metres per
// object unit; the object goes to t = (-fit.center, d_min / k - z_near),
// z_near the least camera z of the occupied voxels (their nearest corner), so
// its nearest point sits at the input's nearest depth and its box centre on
// the optical axis. The camera's intrinsics map the bounding box of the
// voxels' exact projection (from their corners, not from sampled rays) onto
// the image with the adapter's rule (square side max(w, h) * (1 + 2 margin),
// centred), as the input crop was cut; one pinhole render through them.
// depth (required): camera z of the hit, object units, 0 where there is no
// hit; *fit: the orthographic fit (fit->side is the object-unit width of the
// crop). kEmptyMask for an empty grid, a render with no hit, or values that
// leave no usable camera (a voxel corner within 1e-3 object units of the
// camera plane; then the buffers hold the orthographic render (a));
// kInvalidArgument for a null pointer, bad size or margin, or non-positive /
// non-finite crop values. d_mean is checked but not used.
Status raycast_pinhole_fitted(const VoxelGrid& grid, const float R[9], int size,
                              float margin, const PinholeCrop& crop, float* depth,
                              uint8_t* silhouette, OrthoFit* fit);

// The camera of (c) alone: the pose t of the object (scale 1, R as given)
// and the intrinsics of the size x size render, and the orthographic fit;
// (c)'s statuses except that of the render itself (kEmptyMask: no usable
// camera). raycast_pinhole(grid, R, t, 1, K, size, size, ...) renders (c)'s
// image.
Status raycast_pinhole_fitted_camera(const VoxelGrid& grid, const float R[9], int size,
                                     float margin, const PinholeCrop& crop, float t[3],
                                     Intrinsics* K, OrthoFit* fit);

// Today's scalar walker, kept as the reference of the dispatched paths above
// (every ISA variant gives its bits exactly) and as their benchmark baseline:
// the same setup, then trace() per ray; the fitted perspective render's
// steps with the scalar walker and the scalar projected box.
Status raycast_ortho_fitted_scalar(const VoxelGrid& grid, const float R[9], int size,
                                   float margin, float* depth, uint8_t* silhouette,
                                   OrthoFit* fit);
Status raycast_pinhole_scalar(const VoxelGrid& grid, const float R[9], const float t[3],
                              float scale, const Intrinsics& K, int width, int height,
                              float* depth, uint8_t* silhouette);
Status raycast_pinhole_fitted_scalar(const VoxelGrid& grid, const float R[9], int size,
                                     float margin, const PinholeCrop& crop, float* depth,
                                     uint8_t* silhouette, OrthoFit* fit);

// Brute-force references for tests: the fitted box from every occupied voxel,
// and a ray/box slab test of every occupied voxel against each pixel its
// projection may cover. They use a static scratch image: not reentrant.
Status raycast_ortho_fitted_ref(const VoxelGrid& grid, const float R[9],
                                int size, float margin, float* depth,
                                uint8_t* silhouette, OrthoFit* fit);
Status raycast_pinhole_ref(const VoxelGrid& grid, const float R[9],
                           const float t[3], float scale, const Intrinsics& K,
                           int width, int height, float* depth,
                           uint8_t* silhouette);

}  // namespace hbeo::kernels
