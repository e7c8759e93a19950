// Statistics of the evaluation tables: mean angular error with its 95 %
// confidence interval (Student t), gross-error rate, median, and discretised
// azimuth / elevation accuracy (the paper's table 3).
#pragma once
#include <vector>

namespace hbeo::eval {

struct Summary {
  int n = 0;
  double mean = 0, ci95 = 0;  // ci95: half-width of the 95 % interval of the mean (NaN for n < 2)
  double median = 0;
  double gross_rate = 0;      // fraction of errors > gross_deg
  // Half-width over per-object means (set by aggregate(); NaN if unset or < 2 objects).
  double ci95_objects = __builtin_nan("");
};

// Two-sided 95 % quantile of Student's t with dof degrees of freedom (dof >= 1).
double t_quantile_975(int dof);
// Summary over errors in degrees; gross means strictly above gross_deg.
Summary summarize(const std::vector<double>& err_deg, double gross_deg = 15.0);
double median(std::vector<double> v);
// Views of one object are correlated: the 95 % half-width of the mean of the
// cluster means (t with clusters - 1 dof), each cluster one object.
double ci95_clustered(const std::vector<double>& x, const std::vector<int>& cluster);

// Azimuth bins of width 360/n centred on 0 deg (bin 0 = [-w/2, w/2)), so the
// front view is one bin; any angle, wraps around. n >= 1.
int azimuth_bin(double az_deg, int n);
// Elevation bins of width 180/n over [-90, 90] (90 itself in the last bin).
int elevation_bin(double el_deg, int n);
// Fraction of pairs that fall in the same bin.
double bin_accuracy(const std::vector<double>& pred_deg, const std::vector<double>& truth_deg,
                    int n, bool azimuth);

}  // namespace hbeo::eval
