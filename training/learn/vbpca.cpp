#include "vbpca.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace hbeo::learn {

namespace {

constexpr double kLn2Pi = 1.8378770664093453;

// KL(Gamma(a, b) || Gamma(a0, b0)), rate parametrisation.
double kl_gamma(double a, double b, double a0, double b0) {
  return (a - a0) * digamma(a) - std::lgamma(a) + std::lgamma(a0) +
         a0 * (std::log(b) - std::log(b0)) + a * (b0 - b) / b;
}

double logdet_spd(const Eigen::MatrixXd& S) {
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
}

Eigen::MatrixXd inverse_spd(const Eigen::MatrixXd& A) {
  return A.llt().solve(Eigen::MatrixXd::Identity(A.rows(), A.cols()));
}

}  // namespace

double digamma(double x) {
  // Recurrence up to x >= 10, then the asymptotic series (error < 1e-13).
  double r = 0;
  while (x < 10) {
    r -= 1 / x;
    x += 1;
  }
  const double f = 1 / (x * x);
  return r + std::log(x) - 0.5 / x -
         f * (1.0 / 12 - f * (1.0 / 120 - f * (1.0 / 252 - f * (1.0 / 240 - f / 132))));
}

std::vector<int> VbpcaResult::active(double rel_thresh) const {
  std::vector<int> out;
  const Eigen::VectorXd n2 = W.colwise().squaredNorm().transpose();
  const double mx = n2.size() ? n2.maxCoeff() : 0.0;
  for (int j = 0; j < n2.size(); ++j)
    if (n2[j] > rel_thresh * mx && mx > 0) out.push_back(j);
  return out;
}

VbpcaResult vbpca(const Eigen::MatrixXd& Y, const VbpcaOptions& opt) {
  const int D = static_cast<int>(Y.rows());
  const int N = static_cast<int>(Y.cols());
  const int q = opt.q;
  const double a0 = opt.a0, b0 = opt.b0, beta = opt.beta;

  // Initialisation from PCA of the centred data (through the N x N Gram
  // matrix, since D >> N for voxel grids); unused directions get small noise.
  Eigen::VectorXd mum = Y.rowwise().mean();
  Eigen::MatrixXd Yc = Y.colwise() - mum;
  Eigen::MatrixXd Wm = Eigen::MatrixXd::Zero(D, q);
  Eigen::MatrixXd Xm = Eigen::MatrixXd::Zero(q, N);
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Yc.transpose() * Yc);
    std::mt19937_64 rng(opt.seed);
    std::normal_distribution<double> nd(0.0, 1.0);
    const double total = std::max(Yc.squaredNorm(), 1e-30);
    for (int j = 0; j < q; ++j) {
      const int k = N - 1 - j;
      const double lam = k >= 0 ? es.eigenvalues()[k] : 0.0;
      if (k >= 0 && lam > 1e-12 * total) {
        const Eigen::VectorXd v = es.eigenvectors().col(k);
        Wm.col(j) = Yc * v / std::sqrt(static_cast<double>(N));
        Xm.row(j) = std::sqrt(static_cast<double>(N)) * v.transpose();
      } else {
        for (int i = 0; i < D; ++i) Wm(i, j) = 1e-3 * std::sqrt(total / (double(D) * N)) * nd(rng);
      }
    }
  }
  Eigen::MatrixXd Sw = Eigen::MatrixXd::Zero(q, q);
  Eigen::MatrixXd Sx = Eigen::MatrixXd::Identity(q, q);
  double smu2 = 0;
  const double aa = a0 + 0.5 * D;
  Eigen::VectorXd ba(q);
  for (int j = 0; j < q; ++j) ba[j] = b0 + 0.5 * std::max(Wm.col(j).squaredNorm(), 1e-12);
  const double at = a0 + 0.5 * double(N) * D;
  double bt = b0 + 0.5 * std::max((Yc - Wm * Xm).squaredNorm(), 1e-12 * double(N) * D);

  const double sumYsq = Y.squaredNorm();
  const Eigen::VectorXd Ysum = Y.rowwise().sum();

  VbpcaResult res;
  double prev = -INFINITY;
  for (int it = 0; it < opt.max_iters; ++it) {
    const double tau = at / bt;
    Eigen::VectorXd alpha = ba.unaryExpr([aa](double b) { return aa / b; });

    // q(X): shared covariance, means per observation.
    Eigen::MatrixXd WtW = Wm.transpose() * Wm + double(D) * Sw;
    Sx = inverse_spd(Eigen::MatrixXd::Identity(q, q) + tau * WtW);
    Xm = tau * Sx * (Wm.transpose() * (Y.colwise() - mum));

    // q(mu): isotropic, precision beta + N tau.
    smu2 = 1.0 / (beta + double(N) * tau);
    mum = tau * smu2 * (Ysum - Wm * Xm.rowwise().sum());

    // q(W): every row of W shares the covariance Sw.
    const Eigen::MatrixXd Sxx = Xm * Xm.transpose() + double(N) * Sx;
    Eigen::MatrixXd Aw = tau * Sxx;
    Aw.diagonal() += alpha;
    Sw = inverse_spd(Aw);
    const Eigen::MatrixXd YXt = Y * Xm.transpose();
    const Eigen::MatrixXd MuXt = mum * Xm.rowwise().sum().transpose();
    Wm = tau * (YXt - MuXt) * Sw;

    // q(alpha): ARD, one precision per column (Bishop 1999).
    const Eigen::VectorXd w2 =
        Wm.colwise().squaredNorm().transpose() + double(D) * Sw.diagonal();
    ba = (b0 + 0.5 * w2.array()).matrix();
    alpha = ba.unaryExpr([aa](double b) { return aa / b; });

    // q(tau): expected squared reconstruction error under all factors.
    WtW = Wm.transpose() * Wm + double(D) * Sw;
    const double esq = sumYsq + double(N) * (mum.squaredNorm() + D * smu2) +
                       (WtW.cwiseProduct(Sxx)).sum() +
                       2.0 * mum.dot(Wm * Xm.rowwise().sum()) -
                       2.0 * Wm.cwiseProduct(YXt).sum() - 2.0 * mum.dot(Ysum);
    bt = b0 + 0.5 * std::max(esq, 0.0);
    const double tau_n = at / bt;

    // Lower bound, term by term.
    const double lt = digamma(at) - std::log(bt);
    double L = 0.5 * double(N) * D * (lt - kLn2Pi) - 0.5 * tau_n * esq;
    L += -0.5 * (double(N) * Sx.trace() + Xm.squaredNorm() - double(N) * q -
                 double(N) * logdet_spd(Sx));
    for (int j = 0; j < q; ++j)
      L += 0.5 * D * (digamma(aa) - std::log(ba[j]) - kLn2Pi) - 0.5 * alpha[j] * w2[j];
    L += D * (0.5 * q * (1.0 + kLn2Pi) + 0.5 * logdet_spd(Sw));
    L += -0.5 * (beta * (mum.squaredNorm() + D * smu2) - D - D * std::log(beta * smu2));
    for (int j = 0; j < q; ++j) L -= kl_gamma(aa, ba[j], a0, b0);
    L -= kl_gamma(at, bt, a0, b0);

    res.bound.push_back(L);
    res.iters = it + 1;
    if (std::abs(L - prev) < opt.tol * std::abs(L)) {
      res.converged = true;
      break;
    }
    prev = L;
  }
  res.W = Wm;
  res.mu = mum;
  res.X = Xm;
  res.alpha = ba.unaryExpr([aa](double b) { return aa / b; });
  res.tau = at / bt;
  return res;
}

}  // namespace hbeo::learn
