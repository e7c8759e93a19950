// hbeo candidate renderer — a pose and a shape grid drawn in the input
// crop's frame, so that it compares with the adapted input (DESIGN.md,
// "Network input"). The estimator's steps call it for every candidate;
// tools call it to draw an answer (the paper's figure 2). Allocation-free:
// every buffer is the caller's.
//
//   CropCamera cam = crop_camera(model, adapter_info, /*perspective=*/false);
//   RenderTargets t{sil, depth, sdf, scratch, render_scratch_bytes(cam.size)};
//   render_candidate(grid, R_crop, cam, t, &fit);
//   normalize_candidate_depth(sil, depth, cam.size, fit.side, cam.background, depth);
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/adapter.h"
#include "hbeo/kernels/raycast.h"
#include "hbeo/kernels/status.h"
#include "hbeo/model.h"

namespace hbeo {

// How a candidate is drawn to be comparable with one adapted input crop.
struct CropCamera {
  int size = 0;              // crop edge (ModelDesc::input)
  float margin = 0.0f;       // adapter margin (ModelDesc::adapter_margin)
  float background = 0.0f;   // normalised depth of background pixels
  // false: orthographic, the crop fitted to the silhouette's own box (the
  // paper); true: through the pinhole crop's virtual camera at the input's
  // distance (kernels::raycast_pinhole_fitted).
  bool perspective = false;
  kernels::PinholeCrop pinhole{};  // the input crop's camera (perspective only)
};

// The crop camera of a model for an adapted view: perspective only when
// asked for and the view came from a pinhole camera (info.metric_width > 0
// and pinhole = true).
CropCamera crop_camera(const ModelDesc& m, const kernels::AdapterInfo& info, bool pinhole,
                       bool perspective);

// Buffers of one render, each cam.size^2 long.
struct RenderTargets {
  uint8_t* silhouette = nullptr;  // required: 1 where the ray hits the shape
  float* depth = nullptr;         // raw camera z of the hit, object units (null: none;
                                  // required when cam.perspective)
  float* sdf = nullptr;           // signed distance field of the silhouette (null: none)
  void* scratch = nullptr;        // render_scratch_bytes(cam.size), when sdf is wanted
  std::size_t scratch_bytes = 0;
};
std::size_t render_scratch_bytes(int size);

// Renders grid at crop-frame rotation R (p_crop = R p_obj). *fit (may be
// null): where the object landed (fit->side: object units per crop width).
// kEmptyMask for an empty grid or a render with no hit; other kernel errors
// as they come (kernels/raycast.h, kernels/sdf.h).
Status render_candidate(const kernels::VoxelGrid& grid, const float R[9], const CropCamera& cam,
                        const RenderTargets& out, kernels::OrthoFit* fit);

// A raw render's depth normalised as the adapter normalises the input crop:
// relative to the nearest hit, in crop widths (side = fit.side); background
// where there is no hit. out may alias depth. The verifier's depth term
// normalises only the pixels it reads, with the same kernels
// (kernels/depth.h: render_near_depth, normalized_depth).
void normalize_candidate_depth(const uint8_t* silhouette, const float* depth, int size,
                               float side, float background, float* out);

// The SDF of an input mask (the adapter's crop mask), as the verifier takes it.
Status mask_sdf(const uint8_t* mask, int size, float* sdf, void* scratch, std::size_t scratch_bytes);

// The decoded shape (paper eq. 2) into occupancy (grid^3 floats) and, when
// grid is not null, thresholded at the model's shape_threshold into the grid
// the renderer walks.
Status decode_shape(const ModelDesc& m, const float* coeff, float* occupancy,
                    kernels::VoxelGrid* grid);

}  // namespace hbeo
