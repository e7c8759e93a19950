// The shape subspace (paper eq. 1-2): per-class VBPCA, then one orthonormal
// basis spanning [W_1 ... W_m, mu_1 ... mu_m] by SVD, int8-quantised with one
// f32 scale per basis vector (decode.h, docs/weights-format.md). Host only.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "data/dataset.h"

namespace hbeo::learn {

struct Subspace {
  int grid = 32;
  int dim = 0;                     // d
  std::vector<std::string> classes;
  Eigen::MatrixXf basis;           // grid^3 x d, orthonormal columns, by singular value
  std::vector<int8_t> q_basis;     // d x grid^3, basis-vector-major
  std::vector<float> q_scale;      // d
  int n_voxels() const { return grid * grid * grid; }
  // Basis column j as the int8 file stores it: q_basis[j][v] * q_scale[j].
  Eigen::MatrixXf dequantised() const;
};

// Orthonormal basis of the span of the columns of M (thin SVD), columns
// ordered by singular value; at most `dim` of them, fewer if M has lower rank
// (rank cut at rel_tol of the largest singular value).
Eigen::MatrixXd orthonormal_span(const Eigen::MatrixXd& M, int dim, double rel_tol = 1e-9);

// Symmetric int8 quantisation per basis vector: scale = max|b| / 127.
void quantise(Subspace* s);

// Solid voxels of an object as a {0,1} vector, index x + g(y + g z).
Eigen::VectorXf voxel_vector(const data::Object& o, int grid);

// IoU of the voxels above thr of B_k B_k^T o (first k columns) against o.
double reconstruction_iou(const Eigen::MatrixXf& B, int k, const Eigen::VectorXf& o, float thr = 0.5f);
double iou(const Eigen::VectorXf& pred, const Eigen::VectorXf& truth, float thr = 0.5f);

struct SubspaceOptions {
  int dim = 64;
  int per_class_dim = 0;  // 0: ceil(dim / classes) - 1
  int max_iters = 500;
  bool verbose = true;
};

struct ClassReport {
  std::string name;
  int train_objects = 0, heldout_objects = 0, active_components = 0;
  int vbpca_iters = 0;
  std::vector<int> dims;            // 16, 32, 64 (those <= d)
  std::vector<double> iou_f32, iou_s8;  // mean over held-out objects
};

// Builds the subspace from the dataset's train objects; reports per class on
// the val/test objects.
Subspace build_subspace(const data::Dataset& ds, const SubspaceOptions& opt,
                        std::vector<ClassReport>* report);

// Own small file: magic HBEOSS01, u32 grid, d, classes, names, f32 basis.
bool save_subspace(const std::string& path, const Subspace& s, std::string* error);
bool load_subspace(const std::string& path, Subspace* s, std::string* error);

}  // namespace hbeo::learn
