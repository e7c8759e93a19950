// Solid voxelization of a triangle mesh in the canonical frame:
// surface voxels by exact triangle/box overlap (separating axis test), then a
// 6-connected flood fill of the outside from a padded border; every voxel the
// fill does not reach is inside. Robust to holes smaller than a voxel and to
// overlapping parts (their union comes out solid).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh.h"

namespace hbeo::data {

struct VoxelStats {
  int surface = 0, inside = 0;  // surface voxels, voxels filled as interior
};

// Grid covers [-0.5, 0.5]^3, voxel (x, y, z) at index x + g*(y + g*z).
// occ gets g^3 bytes (0/1). Triangles outside the cube are clipped away.
bool voxelize_solid(const Mesh& m, int g, std::vector<uint8_t>* occ,
                    VoxelStats* stats, std::string* error);
// Packs 0/1 bytes into the dataset's bit layout (dataset.h).
std::vector<uint8_t> pack_voxels(const std::vector<uint8_t>& occ);

}  // namespace hbeo::data
