#include "mesh.h"

#include <zip.h>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <cmath>
#include <functional>

namespace hbeo::data {

void Mesh::append(const Mesh& m) {
  const uint32_t base = uint32_t(num_vertices());
  v.insert(v.end(), m.v.begin(), m.v.end());
  for (uint32_t i : m.f) f.push_back(base + i);
}

namespace {

constexpr unsigned kAssimpFlags = aiProcess_Triangulate | aiProcess_SortByPType |
                                  aiProcess_PreTransformVertices;
// For one node of the scene the graph must stay: PreTransformVertices would
// merge it away. The node's transforms are applied here instead.
constexpr unsigned kAssimpNodeFlags = aiProcess_Triangulate | aiProcess_SortByPType;

// The triangles of one assimp mesh, appended to m; its vertices mapped by M
// when M is given (else taken as they are).
void append_triangles(const aiMesh* am, const aiMatrix4x4* M, Mesh* m) {
  if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) return;
  const uint32_t base = uint32_t(m->num_vertices());
  for (unsigned i = 0; i < am->mNumVertices; ++i) {
    const aiVector3D p = M ? *M * am->mVertices[i] : am->mVertices[i];
    m->v.push_back(p.x);
    m->v.push_back(p.y);
    m->v.push_back(p.z);
  }
  for (unsigned i = 0; i < am->mNumFaces; ++i) {
    const aiFace& fc = am->mFaces[i];
    if (fc.mNumIndices != 3) continue;  // lines and points of AC3D files
    for (int k = 0; k < 3; ++k) m->f.push_back(base + fc.mIndices[k]);
  }
}

bool from_scene(const aiScene* sc, const std::string& label, Mesh* out, std::string* error) {
  if (!sc || !sc->mRootNode) {
    *error = label + ": assimp could not parse the file";
    return false;
  }
  Mesh m;
  // PreTransformVertices has baked every node transform into the meshes.
  for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) append_triangles(sc->mMeshes[mi], nullptr, &m);
  if (m.f.empty()) {
    *error = label + ": no triangles in the file";
    return false;
  }
  *out = std::move(m);
  return true;
}

void find_nodes(const aiNode* n, const std::string& name, std::vector<const aiNode*>* hits) {
  if (name == n->mName.C_Str()) hits->push_back(n);
  for (unsigned c = 0; c < n->mNumChildren; ++c) find_nodes(n->mChildren[c], name, hits);
}

// Every mesh of n and its children, each in its world transform
// (parent_world: the product of n's ancestors' transforms, root first).
void append_subtree(const aiScene* sc, const aiNode* n, const aiMatrix4x4& parent_world, Mesh* m) {
  const aiMatrix4x4 world = parent_world * n->mTransformation;
  for (unsigned i = 0; i < n->mNumMeshes; ++i)
    if (n->mMeshes[i] < sc->mNumMeshes) append_triangles(sc->mMeshes[n->mMeshes[i]], &world, m);
  for (unsigned c = 0; c < n->mNumChildren; ++c) append_subtree(sc, n->mChildren[c], world, m);
}

// The names of the root's children (the root's own name when it has none),
// for the error of a name that matches no node.
std::string top_level_names(const aiNode* root) {
  constexpr unsigned kMax = 60;
  std::string s;
  if (root->mNumChildren == 0) return std::string("'") + root->mName.C_Str() + "'";
  for (unsigned c = 0; c < root->mNumChildren && c < kMax; ++c)
    s += std::string(c ? ", " : "") + "'" + root->mChildren[c]->mName.C_Str() + "'";
  if (root->mNumChildren > kMax) s += " and " + std::to_string(root->mNumChildren - kMax) + " more";
  return s;
}

bool from_scene_node(const aiScene* sc, const std::string& label, const std::string& node, Mesh* out,
                     std::string* error) {
  if (!sc || !sc->mRootNode) {
    *error = label + ": assimp could not parse the file";
    return false;
  }
  std::vector<const aiNode*> hits;
  find_nodes(sc->mRootNode, node, &hits);
  if (hits.empty()) {
    *error = label + ": no node named '" + node + "' in the scene (top-level nodes: " +
             top_level_names(sc->mRootNode) + ")";
    return false;
  }
  if (hits.size() > 1) {
    *error = label + ": " + std::to_string(hits.size()) + " nodes are named '" + node +
             "'; a node selected with '#' must have a name of its own in the scene";
    return false;
  }
  aiMatrix4x4 parent_world;  // identity
  for (const aiNode* p = hits[0]->mParent; p; p = p->mParent) parent_world = p->mTransformation * parent_world;
  Mesh m;
  append_subtree(sc, hits[0], parent_world, &m);
  if (m.f.empty()) {
    *error = label + ": no triangles under node '" + node + "'";
    return false;
  }
  *out = std::move(m);
  return true;
}

}  // namespace

bool split_node_selector(const std::string& mesh, std::string* path, std::string* node) {
  const size_t hash = mesh.find('#');
  if (hash == std::string::npos) {
    *path = mesh;
    node->clear();
    return false;
  }
  *path = mesh.substr(0, hash);
  *node = mesh.substr(hash + 1);
  return true;
}

bool load_mesh_file(const std::string& path, Mesh* out, std::string* error, const std::string& node) {
  Assimp::Importer imp;
  const aiScene* sc = imp.ReadFile(path, node.empty() ? kAssimpFlags : kAssimpNodeFlags);
  if (!sc) {
    *error = path + ": cannot load mesh (" + imp.GetErrorString() + ")";
    return false;
  }
  return node.empty() ? from_scene(sc, path, out, error) : from_scene_node(sc, path, node, out, error);
}

bool load_mesh_memory(const void* data, size_t size, const std::string& hint,
                      const std::string& label, Mesh* out, std::string* error, const std::string& node) {
  Assimp::Importer imp;
  const aiScene* sc =
      imp.ReadFileFromMemory(data, size, node.empty() ? kAssimpFlags : kAssimpNodeFlags, hint.c_str());
  if (!sc) {
    *error = label + ": cannot load mesh (" + imp.GetErrorString() + ")";
    return false;
  }
  return node.empty() ? from_scene(sc, label, out, error) : from_scene_node(sc, label, node, out, error);
}

bool read_zip_entry(const std::string& zip_path, const std::string& inner, std::vector<char>* out,
                    std::string* error) {
  int zerr = 0;
  zip_t* z = zip_open(zip_path.c_str(), ZIP_RDONLY, &zerr);
  if (!z) {
    *error = zip_path + ": cannot open archive (libzip error " + std::to_string(zerr) + ")";
    return false;
  }
  std::string name = inner;
  zip_int64_t idx = zip_name_locate(z, name.c_str(), 0);
  if (idx < 0) idx = zip_name_locate(z, ("/" + name).c_str(), 0);
  if (idx < 0) {
    zip_close(z);
    *error = zip_path + ": no entry '" + inner + "'";
    return false;
  }
  zip_stat_t st;
  zip_stat_index(z, zip_uint64_t(idx), 0, &st);
  std::vector<char> buf(size_t(st.size));
  zip_file_t* zf = zip_fopen_index(z, zip_uint64_t(idx), 0);
  const bool ok = zf && zip_fread(zf, buf.data(), st.size) == zip_int64_t(st.size);
  if (zf) zip_fclose(zf);
  zip_close(z);
  if (!ok) {
    *error = zip_path + ": cannot read entry '" + inner + "'";
    return false;
  }
  out->swap(buf);
  return true;
}

bool load_mesh_zip(const std::string& zip_path, const std::string& inner, Mesh* out,
                   std::string* error, const std::string& node) {
  std::vector<char> buf;
  if (!read_zip_entry(zip_path, inner, &buf, error)) return false;
  std::string ext = inner.substr(inner.find_last_of('.') + 1);
  return load_mesh_memory(buf.data(), buf.size(), ext, zip_path + "!" + inner, out, error, node);
}

void apply_linear(Mesh* m, const std::array<double, 9>& M) {
  for (size_t i = 0; i < m->v.size(); i += 3) {
    const double x = m->v[i], y = m->v[i + 1], z = m->v[i + 2];
    m->v[i] = float(M[0] * x + M[1] * y + M[2] * z);
    m->v[i + 1] = float(M[3] * x + M[4] * y + M[5] * z);
    m->v[i + 2] = float(M[6] * x + M[7] * y + M[8] * z);
  }
}

bool mesh_bounds(const Mesh& m, Aabb* b, std::string* error) {
  if (m.f.empty() || m.v.empty()) {
    *error = "empty mesh (no triangles)";
    return false;
  }
  for (int k = 0; k < 3; ++k) { b->lo[k] = INFINITY; b->hi[k] = -INFINITY; }
  // Bounds over referenced vertices only: stray unreferenced points must not move the centre.
  for (size_t t = 0; t < m.f.size(); ++t) {
    const uint32_t vi = m.f[t];
    if (size_t(vi) >= m.num_vertices()) {
      *error = "triangle index out of range";
      return false;
    }
    for (int k = 0; k < 3; ++k) {
      const double c = m.v[3 * size_t(vi) + k];
      if (!std::isfinite(c)) {
        *error = "non-finite vertex coordinate";
        return false;
      }
      b->lo[k] = std::min(b->lo[k], c);
      b->hi[k] = std::max(b->hi[k], c);
    }
  }
  return true;
}

bool fit_extents(Mesh* m, const double size[3], std::string* error) {
  Aabb b;
  if (!mesh_bounds(*m, &b, error)) return false;
  for (int k = 0; k < 3; ++k) {
    const double e = b.hi[k] - b.lo[k];
    if (!(e > 0) || !(size[k] > 0)) {
      *error = "degenerate extent on axis " + std::to_string(k);
      return false;
    }
  }
  for (size_t i = 0; i < m->v.size(); i += 3)
    for (int k = 0; k < 3; ++k) {
      const double e = b.hi[k] - b.lo[k];
      m->v[i + k] = float((m->v[i + k] - 0.5 * (b.lo[k] + b.hi[k])) * (size[k] / e));
    }
  return true;
}

bool normalize_canonical(Mesh* m, double ext[3], std::string* error) {
  Aabb b;
  if (!mesh_bounds(*m, &b, error)) return false;
  double longest = 0;
  for (int k = 0; k < 3; ++k) {
    ext[k] = b.hi[k] - b.lo[k];
    longest = std::max(longest, ext[k]);
  }
  if (!(longest > 0)) {
    *error = "degenerate mesh (zero extent)";
    return false;
  }
  const double s = 1.0 / longest;  // longest extent 1 = longest half-extent 0.5
  for (size_t i = 0; i < m->v.size(); i += 3)
    for (int k = 0; k < 3; ++k) m->v[i + k] = float((m->v[i + k] - 0.5 * (b.lo[k] + b.hi[k])) * s);
  return true;
}

}  // namespace hbeo::data
