// Triangle meshes for the offline pipeline: loading (assimp, sweethome3d zip
// archives), linear maps, normalisation to the canonical frame
// (DESIGN.md: +X front, +Y up, centred on the AABB, longest half-extent 0.5).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hbeo::data {

struct Mesh {
  std::vector<float> v;     // x, y, z per vertex
  std::vector<uint32_t> f;  // three vertex indices per triangle
  size_t num_vertices() const { return v.size() / 3; }
  size_t num_triangles() const { return f.size() / 3; }
  void append(const Mesh& m);
};

struct Aabb {
  double lo[3], hi[3];
};

// Node transforms applied, triangles only (lines and points dropped).
// hint: file extension for in-memory data ("obj", "ac"); empty for a file.
// node: empty for the whole scene; else the one node of the scene graph with
// that name (at any depth) with all its children, in its world transform
// (every parent's transform applied), nothing else of the file. A name that
// matches no node (the error lists the top-level node names) or more than
// one is an error naming the file and the name.
bool load_mesh_file(const std::string& path, Mesh* out, std::string* error, const std::string& node = {});
bool load_mesh_memory(const void* data, size_t size, const std::string& hint,
                      const std::string& label, Mesh* out, std::string* error,
                      const std::string& node = {});
// A manifest mesh path with a node selector, "FILE#NODE" (also
// "ARCHIVE!INNER#NODE"): *path gets what is before the first '#', *node what
// is after it. Without a '#': *path = mesh, *node empty, returns false.
bool split_node_selector(const std::string& mesh, std::string* path, std::string* node);
// The bytes of one entry of a zip archive (a leading '/' in the archive's
// names is accepted).
bool read_zip_entry(const std::string& zip_path, const std::string& inner, std::vector<char>* out,
                    std::string* error);
// "archive.sh3f" + "inner/path.obj": reads the OBJ out of the zip (node: as
// for load_mesh_file).
bool load_mesh_zip(const std::string& zip_path, const std::string& inner,
                   Mesh* out, std::string* error, const std::string& node = {});

// p' = M p (row-major 3x3).
void apply_linear(Mesh* m, const std::array<double, 9>& M);
// Fails on an empty mesh or non-finite vertices.
bool mesh_bounds(const Mesh& m, Aabb* box, std::string* error);
// Scales each axis so the AABB extents become size[0..2] (sweethome3d catalog sizes).
bool fit_extents(Mesh* m, const double size[3], std::string* error);
// Centres on the AABB and scales uniformly so the longest half-extent is 0.5.
// extents_before: AABB extents before scaling (mesh units).
bool normalize_canonical(Mesh* m, double extents_before[3], std::string* error);

}  // namespace hbeo::data
