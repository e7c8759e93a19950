#include "hbeo/renderer.h"

#include "hbeo/kernels/decode.h"
#include "hbeo/kernels/depth.h"
#include "hbeo/kernels/sdf.h"

namespace hbeo {

namespace k = hbeo::kernels;

CropCamera crop_camera(const ModelDesc& m, const k::AdapterInfo& info, bool pinhole,
                       bool perspective) {
  CropCamera c;
  c.size = m.input;
  c.margin = m.adapter_margin;
  c.background = m.adapter_background;
  c.perspective = perspective && pinhole;
  if (c.perspective) c.pinhole = k::PinholeCrop{info.d_min, info.d_mean, info.metric_width};
  return c;
}

std::size_t render_scratch_bytes(int size) { return k::sdf_scratch_bytes(size, size); }

Status render_candidate(const k::VoxelGrid& grid, const float R[9], const CropCamera& cam,
                        const RenderTargets& out, k::OrthoFit* fit) {
  if (out.silhouette == nullptr || (cam.perspective && out.depth == nullptr))
    return Status::kInvalidArgument;
  k::OrthoFit f{};
  Status s = cam.perspective
                 ? k::raycast_pinhole_fitted(grid, R, cam.size, cam.margin, cam.pinhole,
                                             out.depth, out.silhouette, &f)
                 : k::raycast_ortho_fitted(grid, R, cam.size, cam.margin, out.depth,
                                           out.silhouette, &f);
  if (fit != nullptr) *fit = f;
  if (ok(s) && out.sdf != nullptr)
    s = k::sdf_f32_u8(out.silhouette, cam.size, cam.size, out.sdf, out.scratch, out.scratch_bytes);
  return s;
}

void normalize_candidate_depth(const uint8_t* sil, const float* depth, int size, float side,
                               float background, float* out) {
  const int px = size * size;
  const float zmin = k::render_near_depth(sil, depth, px);
  for (int p = 0; p < px; ++p)
    out[p] = sil[p] != 0 ? k::normalized_depth(depth[p], zmin, side) : background;
}

Status mask_sdf(const uint8_t* mask, int size, float* sdf, void* scratch, std::size_t bytes) {
  return k::sdf_f32_u8(mask, size, size, sdf, scratch, bytes);
}

Status decode_shape(const ModelDesc& m, const float* coeff, float* occupancy, k::VoxelGrid* grid) {
  if (coeff == nullptr || occupancy == nullptr) return Status::kInvalidArgument;
  const int nvox = m.grid * m.grid * m.grid;
  k::decode_s8_f32(m.shape_dim, nvox, m.basis, m.basis_scale, m.shape_mean, coeff, occupancy);
  if (grid == nullptr) return Status::kOk;
  return k::voxel_grid_build_f32(occupancy, m.grid, m.shape_threshold, grid);
}

}  // namespace hbeo
