#include "stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hbeo::eval {

namespace {

// Continued fraction of the regularised incomplete beta (Lentz's method).
double beta_cf(double a, double b, double x) {
  const double tiny = 1e-300;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 300; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a - 1.0 + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + 1.0 + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < 1e-15) break;
  }
  return h;
}

double inc_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double lbt = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) +
                     b * std::log(1.0 - x);
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(lbt) * beta_cf(a, b, x) / a;
  return 1.0 - std::exp(lbt) * beta_cf(b, a, 1.0 - x) / b;
}

// P(T <= t) for t >= 0.
double t_cdf(double t, int dof) {
  const double v = dof;
  return 1.0 - 0.5 * inc_beta(v / 2.0, 0.5, v / (v + t * t));
}

}  // namespace

double t_quantile_975(int dof) {
  if (dof < 1) return std::numeric_limits<double>::quiet_NaN();
  double lo = 0.0, hi = 1000.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (t_cdf(mid, dof) < 0.975 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Summary summarize(const std::vector<double>& e, double gross_deg) {
  Summary s;
  s.n = int(e.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (e.empty()) {
    s.mean = s.ci95 = s.median = s.gross_rate = nan;
    return s;
  }
  double sum = 0;
  int gross = 0;
  for (double x : e) {
    sum += x;
    gross += x > gross_deg;
  }
  s.mean = sum / s.n;
  s.gross_rate = double(gross) / s.n;
  s.median = median(e);
  if (s.n < 2) {
    s.ci95 = nan;
  } else {
    double ss = 0;
    for (double x : e) ss += (x - s.mean) * (x - s.mean);
    const double sd = std::sqrt(ss / (s.n - 1));
    s.ci95 = t_quantile_975(s.n - 1) * sd / std::sqrt(double(s.n));
  }
  return s;
}

double ci95_clustered(const std::vector<double>& x, const std::vector<int>& cluster) {
  if (x.size() != cluster.size()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<int, double>> v;
  for (size_t i = 0; i < x.size(); ++i) v.push_back({cluster[i], x[i]});
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> means;
  for (size_t i = 0; i < v.size();) {
    size_t j = i;
    double s = 0;
    while (j < v.size() && v[j].first == v[i].first) s += v[j++].second;
    means.push_back(s / double(j - i));
    i = j;
  }
  return summarize(means).ci95;
}

int azimuth_bin(double az_deg, int n) {
  const double w = 360.0 / n;
  double a = std::fmod(az_deg + 0.5 * w, 360.0);
  if (a < 0) a += 360.0;
  int b = int(std::floor(a / w));
  return b >= n ? b - n : b;  // a rounding to exactly 360
}

int elevation_bin(double el_deg, int n) {
  const double w = 180.0 / n;
  int b = int(std::floor((el_deg + 90.0) / w));
  return std::min(n - 1, std::max(0, b));
}

double bin_accuracy(const std::vector<double>& p, const std::vector<double>& t, int n,
                    bool azimuth) {
  if (p.empty() || p.size() != t.size()) return std::numeric_limits<double>::quiet_NaN();
  int hit = 0;
  for (size_t i = 0; i < p.size(); ++i)
    hit += azimuth ? azimuth_bin(p[i], n) == azimuth_bin(t[i], n)
                   : elevation_bin(p[i], n) == elevation_bin(t[i], n);
  return double(hit) / double(p.size());
}

}  // namespace hbeo::eval
