#include "library.h"

#include "voxelize.h"

namespace hbeo::eval {

bool build_shape_library(const std::vector<EvalObject>& objects, const ModelDesc& m, OwnedShapeLibrary* out,
                         std::vector<std::string>* skipped, std::string* error) {
  *out = OwnedShapeLibrary{};
  std::vector<uint8_t> packed(static_cast<size_t>(shape_library_bytes(m.grid)));
  for (const EvalObject& o : objects) {
    int cls = -1;
    for (int c = 0; c < m.n_classes; ++c)
      if (o.cls == m.class_names[c]) cls = c;
    std::vector<uint8_t> occ;
    data::VoxelStats vs;
    std::string verr;
    bool any = false;
    if (cls >= 0 && data::voxelize_solid(o.mesh, m.grid, &occ, &vs, &verr))
      for (uint8_t v : occ) any = any || v != 0;
    if (!any) {
      if (skipped) skipped->push_back(o.name + (cls < 0 ? " (class not in the model)" : " (no voxel)"));
      continue;
    }
    shape_library_pack(occ.data(), m.grid, packed.data());
    out->bits.insert(out->bits.end(), packed.begin(), packed.end());
    out->classes.push_back(static_cast<uint8_t>(cls));
    out->names.push_back(o.name);
  }
  if (out->classes.empty()) {
    *error = "shape library: no exemplar";
    return false;
  }
  out->lib.grid = m.grid;
  out->lib.count = static_cast<int>(out->classes.size());
  out->lib.classes = out->classes.data();
  out->lib.bits = out->bits.data();
  return true;
}

}  // namespace hbeo::eval
