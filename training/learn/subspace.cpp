#include "subspace.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "vbpca.h"

namespace hbeo::learn {

Eigen::MatrixXf Subspace::dequantised() const {
  const int n = n_voxels();
  Eigen::MatrixXf B(n, dim);
  for (int j = 0; j < dim; ++j)
    for (int v = 0; v < n; ++v) B(v, j) = float(q_basis[size_t(j) * n + v]) * q_scale[j];
  return B;
}

Eigen::MatrixXd orthonormal_span(const Eigen::MatrixXd& M, int dim, double rel_tol) {
  if (M.cols() == 0) return Eigen::MatrixXd(M.rows(), 0);
  Eigen::BDCSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU);
  const Eigen::VectorXd& s = svd.singularValues();
  int r = 0;
  while (r < s.size() && r < dim && s[r] > rel_tol * s[0]) ++r;
  return svd.matrixU().leftCols(r);
}

void quantise(Subspace* s) {
  const int n = s->n_voxels();
  s->q_basis.assign(size_t(s->dim) * n, 0);
  s->q_scale.assign(s->dim, 0.0f);
  for (int j = 0; j < s->dim; ++j) {
    const float mx = s->basis.col(j).cwiseAbs().maxCoeff();
    const float scale = mx > 0 ? mx / 127.0f : 1.0f;
    s->q_scale[j] = scale;
    for (int v = 0; v < n; ++v) {
      const float q = std::nearbyint(s->basis(v, j) / scale);
      s->q_basis[size_t(j) * n + v] = int8_t(std::max(-127.0f, std::min(127.0f, q)));
    }
  }
}

Eigen::VectorXf voxel_vector(const data::Object& o, int grid) {
  const int n = grid * grid * grid;
  Eigen::VectorXf v(n);
  for (int i = 0; i < n; ++i) v[i] = float((o.voxels[size_t(i) >> 3] >> (i & 7)) & 1);
  return v;
}

double iou(const Eigen::VectorXf& pred, const Eigen::VectorXf& truth, float thr) {
  long inter = 0, uni = 0;
  for (int i = 0; i < pred.size(); ++i) {
    const bool p = pred[i] > thr, t = truth[i] > 0.5f;
    inter += p && t;
    uni += p || t;
  }
  return uni ? double(inter) / double(uni) : 1.0;
}

double reconstruction_iou(const Eigen::MatrixXf& B, int k, const Eigen::VectorXf& o, float thr) {
  const auto Bk = B.leftCols(k);
  const Eigen::VectorXf c = Bk.transpose() * o;  // eq. 1
  return iou(Bk * c, o, thr);                     // eq. 2
}

Subspace build_subspace(const data::Dataset& ds, const SubspaceOptions& opt,
                        std::vector<ClassReport>* report) {
  const int g = int(ds.grid), n = g * g * g, m = int(ds.classes.size());
  const int q = opt.per_class_dim > 0 ? opt.per_class_dim
                                      : std::max(1, (opt.dim + m - 1) / std::max(m, 1) - 1);
  Eigen::MatrixXd M(n, 0);  // [W_1 ... W_m, mu_1 ... mu_m]
  Eigen::MatrixXd Ytrain(n, 0);
  std::vector<Eigen::VectorXd> mus;
  if (report) report->assign(m, ClassReport{});
  for (int c = 0; c < m; ++c) {
    std::vector<int> idx;
    for (size_t i = 0; i < ds.objects.size(); ++i)
      if (int(ds.objects[i].class_id) == c && ds.objects[i].split == data::Split::kTrain)
        idx.push_back(int(i));
    ClassReport* rep = report ? &(*report)[c] : nullptr;
    if (rep) {
      rep->name = ds.classes[c];
      rep->train_objects = int(idx.size());
    }
    if (idx.empty()) continue;
    Eigen::MatrixXd Y(n, idx.size());
    for (size_t k = 0; k < idx.size(); ++k)
      Y.col(k) = voxel_vector(ds.objects[idx[k]], g).cast<double>();
    VbpcaOptions vo;
    vo.q = std::min<int>(q, std::max<int>(1, int(idx.size()) - 1));
    vo.max_iters = opt.max_iters;
    const VbpcaResult r = vbpca(Y, vo);
    const std::vector<int> act = r.active();
    if (rep) {
      rep->active_components = int(act.size());
      rep->vbpca_iters = r.iters;
    }
    if (opt.verbose)
      std::fprintf(stderr, "subspace: class %s: %zu train objects, q=%d, %zu active, %d iters%s\n",
                   ds.classes[c].c_str(), idx.size(), vo.q, act.size(), r.iters,
                   r.converged ? "" : " (not converged)");
    const int base = int(M.cols());
    M.conservativeResize(Eigen::NoChange, base + int(act.size()));
    for (size_t k = 0; k < act.size(); ++k) M.col(base + int(k)) = r.W.col(act[k]);
    mus.push_back(r.mu);
    const int yb = int(Ytrain.cols());
    Ytrain.conservativeResize(Eigen::NoChange, yb + Y.cols());
    Ytrain.rightCols(Y.cols()) = Y;
  }
  for (const auto& mu : mus) {
    M.conservativeResize(Eigen::NoChange, M.cols() + 1);
    M.col(M.cols() - 1) = mu;
  }
  Eigen::MatrixXd B = orthonormal_span(M, opt.dim);
  // ARD may switch off enough components that the span is thinner than d:
  // fill up with the leading directions of the training data left unexplained.
  if (B.cols() < opt.dim && Ytrain.cols() > 0) {
    const Eigen::MatrixXd R = Ytrain - B * (B.transpose() * Ytrain);
    const Eigen::MatrixXd E = orthonormal_span(R, opt.dim - int(B.cols()), 1e-6);
    B.conservativeResize(Eigen::NoChange, B.cols() + E.cols());
    B.rightCols(E.cols()) = E;
  }
  Subspace s;
  s.grid = g;
  s.dim = int(B.cols());
  s.classes = ds.classes;
  s.basis = B.cast<float>();
  quantise(&s);

  if (report) {
    const Eigen::MatrixXf Bq = s.dequantised();
    for (int c = 0; c < m; ++c) {
      ClassReport& rep = (*report)[c];
      for (int k : {16, 32, 64})
        if (k <= s.dim) rep.dims.push_back(k);
      rep.iou_f32.assign(rep.dims.size(), 0.0);
      rep.iou_s8.assign(rep.dims.size(), 0.0);
      for (const auto& o : ds.objects) {
        if (int(o.class_id) != c || o.split == data::Split::kTrain) continue;
        ++rep.heldout_objects;
        const Eigen::VectorXf v = voxel_vector(o, g);
        for (size_t t = 0; t < rep.dims.size(); ++t) {
          rep.iou_f32[t] += reconstruction_iou(s.basis, rep.dims[t], v);
          rep.iou_s8[t] += reconstruction_iou(Bq, rep.dims[t], v);
        }
      }
      for (size_t t = 0; t < rep.dims.size(); ++t) {
        rep.iou_f32[t] /= std::max(rep.heldout_objects, 1);
        rep.iou_s8[t] /= std::max(rep.heldout_objects, 1);
      }
    }
  }
  return s;
}

bool save_subspace(const std::string& path, const Subspace& s, std::string* error) {
  std::ofstream f(path, std::ios::binary);
  if (!f) {
    if (error) *error = path + ": cannot open for writing";
    return false;
  }
  auto u32 = [&](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
  f.write("HBEOSS01", 8);
  u32(uint32_t(s.grid));
  u32(uint32_t(s.dim));
  u32(uint32_t(s.classes.size()));
  for (const auto& c : s.classes) {
    char name[32] = {0};
    std::strncpy(name, c.c_str(), 31);
    f.write(name, 32);
  }
  f.write(reinterpret_cast<const char*>(s.basis.data()), std::streamsize(sizeof(float) * s.basis.size()));
  if (!f) {
    if (error) *error = path + ": write failed";
    return false;
  }
  return true;
}

bool load_subspace(const std::string& path, Subspace* s, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  auto fail = [&](const char* why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (!f) return fail("cannot open");
  char magic[8];
  uint32_t g = 0, d = 0, m = 0;
  f.read(magic, 8);
  f.read(reinterpret_cast<char*>(&g), 4);
  f.read(reinterpret_cast<char*>(&d), 4);
  f.read(reinterpret_cast<char*>(&m), 4);
  if (!f || std::memcmp(magic, "HBEOSS01", 8) != 0) return fail("not a subspace file");
  if (g == 0 || g > 128 || d == 0 || d > 4096 || m > 1024) return fail("bad header");
  s->grid = int(g);
  s->dim = int(d);
  s->classes.clear();
  for (uint32_t i = 0; i < m; ++i) {
    char name[33] = {0};
    f.read(name, 32);
    s->classes.emplace_back(name);
  }
  s->basis.resize(s->n_voxels(), s->dim);
  f.read(reinterpret_cast<char*>(s->basis.data()), std::streamsize(sizeof(float) * s->basis.size()));
  if (!f) return fail("truncated");
  quantise(s);
  return true;
}

}  // namespace hbeo::learn
