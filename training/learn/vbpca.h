// Variational Bayesian PCA (Bishop 1999; Ilin & Raiko 2010, "Practical
// approaches to PCA with missing values", the fully observed case):
//   y_n = W x_n + mu + e,  e ~ N(0, tau^-1 I),  x_n ~ N(0, I),
//   w_j ~ N(0, alpha_j^-1 I) (ARD per column),  mu ~ N(0, beta^-1 I),
//   tau, alpha_j ~ Gamma(a0, b0).
// Mean-field q(X) q(W) q(mu) q(tau) q(alpha), closed-form coordinate ascent
// until the lower bound stops rising. Host only.
#pragma once
#include <Eigen/Dense>
#include <vector>

namespace hbeo::learn {

struct VbpcaOptions {
  int q = 8;                 // latent dimension before ARD pruning
  int max_iters = 500;
  double tol = 1e-7;         // stop when the bound's relative rise is below this
  double a0 = 1e-3, b0 = 1e-3;  // Gamma prior of tau and alpha (vague)
  double beta = 1e-3;        // precision of the prior on mu
  unsigned seed = 1;         // only breaks ties if the data is rank deficient
};

struct VbpcaResult {
  Eigen::MatrixXd W;        // D x q, posterior mean of the loadings
  Eigen::VectorXd mu;       // D, posterior mean of the offset
  Eigen::MatrixXd X;        // q x N, posterior means of the latents
  Eigen::VectorXd alpha;    // q, posterior mean ARD precisions
  double tau = 0;           // posterior mean noise precision
  std::vector<double> bound;  // lower bound after each iteration
  int iters = 0;
  bool converged = false;
  // Columns whose ARD precision stays finite (the others switched off):
  // ||w_j||^2 above rel_thresh times the largest column.
  std::vector<int> active(double rel_thresh = 1e-4) const;
};

// Y: D x N, one column per observation.
VbpcaResult vbpca(const Eigen::MatrixXd& Y, const VbpcaOptions& opt);

double digamma(double x);

}  // namespace hbeo::learn
