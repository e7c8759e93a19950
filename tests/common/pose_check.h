// Sanity check of an estimator output, shared by the fuzz targets and the
// regular tests: a Result with status kOk or kDeadline must hold finite
// numbers only, and its poses must be rotations (|r| <= pi, R orthonormal with
// det +1). Returns nullptr when the result passes, else static text naming the
// first failure.
#pragma once
#include <cmath>

#include "hbeo/estimator.h"

namespace hbeo_test {

constexpr float kPoseAngleTol = 1e-4f;   // |r| <= pi + this
constexpr float kPoseOrthoTol = 1e-3f;   // |R R^T - I|_max, |det R - 1|

inline bool all_finite(const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// One pose: finite, |r| <= pi, R R^T = I and det R = +1 within tolerance.
inline const char* check_pose(const hbeo::Pose& p) {
  if (!all_finite(p.r, 3)) return "pose r is not finite";
  if (!all_finite(p.R, 9)) return "pose R is not finite";
  const double n = std::sqrt(double(p.r[0]) * p.r[0] + double(p.r[1]) * p.r[1] +
                             double(p.r[2]) * p.r[2]);
  if (n > M_PI + kPoseAngleTol) return "pose |r| > pi";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += double(p.R[3 * i + k]) * p.R[3 * j + k];
      if (std::fabs(d - (i == j ? 1.0 : 0.0)) > kPoseOrthoTol) return "pose R is not orthonormal";
    }
  const float* R = p.R;
  const double det = double(R[0]) * (double(R[4]) * R[8] - double(R[5]) * R[7]) -
                     double(R[1]) * (double(R[3]) * R[8] - double(R[5]) * R[6]) +
                     double(R[2]) * (double(R[3]) * R[7] - double(R[4]) * R[6]);
  if (std::fabs(det - 1.0) > kPoseOrthoTol) return "pose det R != +1";
  return nullptr;
}

// A whole result returned with kOk or kDeadline (other statuses: nothing to
// check, returns nullptr). Checks map and mle (once a step has run), ray_R (a rotation too), the class probabilities, the shape
// coefficients and the candidates (r finite; ln p and ln posterior may be
// -inf, the runtime's value for a zero density, but never NaN).
inline const char* check_result(const hbeo::Result& r) {
  if (r.status != hbeo::Status::kOk && r.status != hbeo::Status::kDeadline) return nullptr;
  if (r.steps_done < 0 || r.steps_done > r.budget) return "steps_done out of range";
  if (r.n_top < 0 || r.n_top > hbeo::kMaxTopK) return "n_top out of range";
  if (r.steps_done > 0 && r.n_top == 0) return "steps done but no candidate";
  if (r.n_top > 0)
    if (const char* why = check_pose(r.map)) return why;
  if (r.steps_done > 0)
    if (const char* why = check_pose(r.mle)) return why;
  hbeo::Pose ray{};
  for (int i = 0; i < 9; ++i) ray.R[i] = r.ray_R[i];
  if (check_pose(ray)) return "ray_R is not a rotation";
  if (r.n_classes < 0 || r.n_classes > hbeo::kMaxClasses) return "n_classes out of range";
  if (!all_finite(r.class_prob, r.n_classes)) return "class probability not finite";
  if (r.n_classes > 0 && (r.class_id < 0 || r.class_id >= r.n_classes)) return "class_id out of range";
  if (r.shape_dim > 0 && (r.shape == nullptr || !all_finite(r.shape, r.shape_dim)))
    return "shape coefficients not finite";
  for (int i = 0; i < r.n_top; ++i) {
    const hbeo::Candidate& c = r.top[i];
    if (!all_finite(c.r_crop, 3)) return "candidate r not finite";
    if (std::isnan(c.log_lik) || std::isnan(c.e_r) || std::isnan(c.log_post))
      return "candidate score is NaN";
  }
  return nullptr;
}

}  // namespace hbeo_test
