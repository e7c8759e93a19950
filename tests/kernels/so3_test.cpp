// SO(3) property tests over random rotations, against double-precision
// references: exp/log round trips (near 0 and near pi too), orthonormality,
// geodesic accuracy at tiny angles, symmetry and triangle inequality, wrap
// equivalence, quaternion conversions, and a cross-architecture hash.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>

#include "hbeo/kernels/rng.h"
#include "hbeo/kernels/so3.h"

namespace hk = hbeo::kernels;

namespace {

constexpr int kCases = 20000;

uint32_t bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

uint64_t fnv1a(uint64_t h, uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    h ^= (v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

// Rodrigues in double.
void exp_ref(const double r[3], double R[9]) {
  const double t = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  double a = 1.0, b = 0.5;
  if (t > 1e-12) {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / (t * t);
  }
  const double c = std::cos(t), x = r[0], y = r[1], z = r[2];
  const double m[9] = {c + b * x * x, b * x * y - a * z, b * x * z + a * y,
                       b * x * y + a * z, c + b * y * y, b * y * z - a * x,
                       b * x * z - a * y, b * y * z + a * x, c + b * z * z};
  std::copy(m, m + 9, R);
}

// Angle of A^T B in double from the given float matrices (well conditioned).
double geodesic_ref_deg(const float A[9], const float B[9]) {
  double m[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += static_cast<double>(A[3 * k + i]) * B[3 * k + j];
      m[3 * i + j] = s;
    }
  const double vx = m[7] - m[5], vy = m[2] - m[6], vz = m[3] - m[1];
  return std::atan2(std::sqrt(vx * vx + vy * vy + vz * vz), m[0] + m[4] + m[8] - 1.0) * 180.0 /
         M_PI;
}

double max_abs_diff(const float* a, const double* b, int n) {
  double e = 0.0;
  for (int i = 0; i < n; ++i) e = std::max(e, std::fabs(a[i] - b[i]));
  return e;
}

double orthonormality_error(const float R[9]) {
  double e = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += static_cast<double>(R[3 * i + k]) * R[3 * j + k];
      e = std::max(e, std::fabs(s - (i == j ? 1.0 : 0.0)));
    }
  const double det = R[0] * (static_cast<double>(R[4]) * R[8] - static_cast<double>(R[5]) * R[7]) -
                     R[1] * (static_cast<double>(R[3]) * R[8] - static_cast<double>(R[5]) * R[6]) +
                     R[2] * (static_cast<double>(R[3]) * R[7] - static_cast<double>(R[4]) * R[6]);
  return std::max(e, std::fabs(det - 1.0));
}

// Random axis-angle vector with |r| = angle.
void random_r(std::mt19937& gen, float angle, float r[3]) {
  std::normal_distribution<double> n(0.0, 1.0);
  double a[3] = {n(gen), n(gen), n(gen)};
  const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (int i = 0; i < 3; ++i) r[i] = static_cast<float>(a[i] / l * angle);
}

void random_rotation(uint64_t i, float R[9]) {
  float q[4];
  hk::rng_uniform_quat(99, 0, i, q);
  hk::quat_to_matrix(q, R);
}

}  // namespace

TEST_CASE("so3_exp matches double Rodrigues and is orthonormal", "[so3]") {
  std::mt19937 gen(1);
  std::uniform_real_distribution<float> ang(0.0f, 3.14159265f);
  std::uniform_real_distribution<float> lg(-9.0f, 0.0f);
  double e_max = 0.0, o_max = 0.0;
  for (int n = 0; n < kCases; ++n) {
    // Half uniform angles, half log-uniform small ones (both sides of the Taylor branch).
    const float t = (n & 1) ? ang(gen) : std::pow(10.0f, lg(gen));
    float r[3], R[9];
    random_r(gen, t, r);
    hk::so3_exp(r, R);
    const double rd[3] = {r[0], r[1], r[2]};
    double Rd[9];
    exp_ref(rd, Rd);
    e_max = std::max(e_max, max_abs_diff(R, Rd, 9));
    o_max = std::max(o_max, orthonormality_error(R));
  }
  std::printf("so3 exp max abs error %.3g, orthonormality error %.3g\n", e_max, o_max);
  REQUIRE(e_max < 1e-6);
  REQUIRE(o_max < 1e-6);
  const float zero[3] = {0, 0, 0};
  float I[9];
  hk::so3_exp(zero, I);
  for (int k = 0; k < 9; ++k) CHECK(I[k] == (k % 4 == 0 ? 1.0f : 0.0f));
}

TEST_CASE("so3_log inverts so3_exp, near 0 and near pi too", "[so3]") {
  std::mt19937 gen(2);
  std::uniform_real_distribution<float> ang(0.0f, 3.1f);
  std::uniform_real_distribution<float> lg(-9.0f, 0.0f);
  std::uniform_real_distribution<float> near_pi(-6.0f, -1.0f);
  double e_mid = 0.0, e_small_rel = 0.0, e_pi = 0.0;
  for (int n = 0; n < kCases; ++n) {
    float t;
    const int kind = n % 3;
    if (kind == 0) t = ang(gen);
    else if (kind == 1) t = std::pow(10.0f, lg(gen));
    else t = 3.14159265f - std::pow(10.0f, near_pi(gen));
    float r[3], R[9], l[3];
    random_r(gen, t, r);
    hk::so3_exp(r, R);
    hk::so3_log(R, l);
    const double ln = std::sqrt(double(l[0]) * l[0] + double(l[1]) * l[1] + double(l[2]) * l[2]);
    REQUIRE(ln <= 3.1415927);
    double e = 0.0;
    for (int i = 0; i < 3; ++i) e = std::max(e, std::fabs(double(l[i]) - r[i]));
    if (kind == 0) e_mid = std::max(e_mid, e);
    if (kind == 1) e_small_rel = std::max(e_small_rel, e / t);
    if (kind == 2) {
      // At pi, r and -r are the same rotation: compare rotations, not vectors.
      float R2[9];
      hk::so3_exp(l, R2);
      double Rd[9];
      const double rd[3] = {r[0], r[1], r[2]};
      exp_ref(rd, Rd);
      e_pi = std::max(e_pi, max_abs_diff(R2, Rd, 9));
      // Away from exactly pi the vector itself is recovered (no sign ambiguity).
      if (3.14159265f - t > 1e-3f) REQUIRE(e < 1e-5);
    }
  }
  std::printf("so3 log(exp(r)) max error: mid %.3g, small relative %.3g, near-pi rotation %.3g\n",
              e_mid, e_small_rel, e_pi);
  REQUIRE(e_mid < 2e-6);
  REQUIRE(e_small_rel < 1e-5);
  REQUIRE(e_pi < 1e-6);
}

TEST_CASE("exp(log(R)) == R for Haar-random rotations", "[so3]") {
  double e_max = 0.0;
  for (int n = 0; n < kCases; ++n) {
    float R[9], l[3], R2[9];
    random_rotation(static_cast<uint64_t>(n), R);
    hk::so3_log(R, l);
    hk::so3_exp(l, R2);
    double e = 0.0;
    for (int k = 0; k < 9; ++k) e = std::max(e, double(std::fabs(R2[k] - R[k])));
    e_max = std::max(e_max, e);
    REQUIRE(std::sqrt(double(l[0]) * l[0] + double(l[1]) * l[1] + double(l[2]) * l[2]) <= 3.1415927);
  }
  std::printf("so3 exp(log(R)) max abs error %.3g\n", e_max);
  REQUIRE(e_max < 1e-6);
}

TEST_CASE("so3_mul, transpose, apply against brute force", "[so3]") {
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (int n = 0; n < kCases; ++n) {
    float A[9], B[9], p[3], AB[9], At[9], Ap[3];
    for (float& v : A) v = u(gen);
    for (float& v : B) v = u(gen);
    for (float& v : p) v = u(gen);
    hk::so3_mul(A, B, AB);
    hk::so3_transpose(A, At);
    hk::so3_apply(A, p, Ap);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        // Same sum order as documented: ((a0 b0 + a1 b1) + a2 b2), bit exact.
        const float e = (A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j]) + A[3 * i + 2] * B[6 + j];
        REQUIRE(bits(AB[3 * i + j]) == bits(e));
        REQUIRE(bits(At[3 * i + j]) == bits(A[3 * j + i]));
      }
      const float e = (A[3 * i] * p[0] + A[3 * i + 1] * p[1]) + A[3 * i + 2] * p[2];
      REQUIRE(bits(Ap[i]) == bits(e));
    }
    // In-place use is allowed.
    float C[9];
    std::copy(A, A + 9, C);
    hk::so3_mul(C, B, C);
    for (int k = 0; k < 9; ++k) REQUIRE(bits(C[k]) == bits(AB[k]));
    std::copy(A, A + 9, C);
    hk::so3_transpose(C, C);
    for (int k = 0; k < 9; ++k) REQUIRE(bits(C[k]) == bits(At[k]));
    float q[3] = {p[0], p[1], p[2]};
    hk::so3_apply(A, q, q);
    for (int k = 0; k < 3; ++k) REQUIRE(bits(q[k]) == bits(Ap[k]));
  }
}

TEST_CASE("so3_geodesic_deg: accurate at small angles, symmetric, triangle inequality", "[so3]") {
  std::mt19937 gen(4);
  std::uniform_real_distribution<float> lg(-7.0f, 0.5f);
  double e_abs = 0.0, e_rel_small = 0.0;
  for (int n = 0; n < kCases; ++n) {
    float A[9], B[9], C[9], D[9], r[3];
    random_rotation(static_cast<uint64_t>(n), A);
    random_rotation(static_cast<uint64_t>(n) + 1000000u, B);
    random_rotation(static_cast<uint64_t>(n) + 2000000u, C);
    // D = A exp(r) with a small, known angle |r| (1e-7 .. 3 rad).
    const float t = std::pow(10.0f, lg(gen));
    random_r(gen, t, r);
    float E[9];
    hk::so3_exp(r, E);
    hk::so3_mul(A, E, D);
    const float gab = hk::so3_geodesic_deg(A, B);
    const float gba = hk::so3_geodesic_deg(B, A);
    REQUIRE(bits(gab) == bits(gba));  // exactly symmetric
    const float gbc = hk::so3_geodesic_deg(B, C), gac = hk::so3_geodesic_deg(A, C);
    REQUIRE(gac <= gab + gbc + 1e-4f);
    REQUIRE(gab >= 0.0f);
    REQUIRE(gab <= 180.0f);
    REQUIRE(hk::so3_geodesic_deg(A, A) == 0.0f);
    e_abs = std::max(e_abs, std::fabs(gab - geodesic_ref_deg(A, B)));
    const float gad = hk::so3_geodesic_deg(A, D);
    const double ref = geodesic_ref_deg(A, D);
    e_abs = std::max(e_abs, std::fabs(gad - ref));
    // The angle is carried by float matrices: absolute error ~ 1e-5 deg at any angle.
    if (t < 1e-2f) e_rel_small = std::max(e_rel_small, std::fabs(gad - t * 180.0 / M_PI));
  }
  std::printf("so3 geodesic max abs error vs double %.3g deg; small known angles %.3g deg\n", e_abs,
              e_rel_small);
  REQUIRE(e_abs < 2e-4);
  REQUIRE(e_rel_small < 1e-4);  // acos of the trace would be off by ~0.02 deg here
  // 180 degrees: a half turn about x.
  const float I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const float Rx[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  CHECK(hk::so3_geodesic_deg(I, Rx) == 180.0f);
}

TEST_CASE("quaternion conversions round-trip with w >= 0", "[so3]") {
  double e_q = 0.0, e_R = 0.0;
  for (int n = 0; n < kCases; ++n) {
    float q[4], R[9], q2[4], R2[9];
    hk::rng_uniform_quat(3, 1, static_cast<uint64_t>(n), q);
    if (n % 4 == 1) {  // half turns (w = 0): Shepperd's other branches
      q[0] = 0.0f;
      const float l = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (int i = 1; i < 4; ++i) q[i] /= l;
    }
    hk::quat_to_matrix(q, R);
    REQUIRE(orthonormality_error(R) < 1e-6);
    hk::matrix_to_quat(R, q2);
    REQUIRE(q2[0] >= 0.0f);
    hk::quat_to_matrix(q2, R2);
    double dq = 0.0, dqn = 0.0;
    for (int i = 0; i < 4; ++i) {
      dq = std::max(dq, double(std::fabs(q2[i] - q[i])));
      dqn = std::max(dqn, double(std::fabs(q2[i] + q[i])));
    }
    e_q = std::max(e_q, n % 4 == 1 ? std::min(dq, dqn) : dq);  // +-q at w = 0
    for (int k = 0; k < 9; ++k) e_R = std::max(e_R, double(std::fabs(R2[k] - R[k])));
    // exp of the quaternion's axis-angle is the same matrix.
    float r[3], R3[9];
    hk::so3_log(R, r);
    hk::so3_exp(r, R3);
    for (int k = 0; k < 9; ++k) REQUIRE(std::fabs(R3[k] - R[k]) < 1e-6f);
  }
  std::printf("so3 quat round trip max error q %.3g, R %.3g\n", e_q, e_R);
  REQUIRE(e_q < 1e-6);
  REQUIRE(e_R < 1e-6);
  const float zero[9] = {0};
  float q[4];
  hk::matrix_to_quat(zero, q);
  CHECK(q[0] == 1.0f);
}

TEST_CASE("so3_wrap returns the same rotation with |r| <= pi", "[so3]") {
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> big(3.2f, 40.0f);
  std::uniform_real_distribution<float> small(0.0f, 3.14f);
  for (int n = 0; n < kCases; ++n) {
    const float t = (n & 1) ? big(gen) : small(gen);
    float r[3], w[3];
    random_r(gen, t, r);
    hk::so3_wrap(r, w);
    const double wn = std::sqrt(double(w[0]) * w[0] + double(w[1]) * w[1] + double(w[2]) * w[2]);
    REQUIRE(wn <= 3.1415927);
    if (t <= 3.14f) {
      for (int i = 0; i < 3; ++i) REQUIRE(bits(w[i]) == bits(r[i]));
    }
    // Same rotation as r, judged in double.
    double Rr[9], Rw[9];
    const double rd[3] = {r[0], r[1], r[2]}, wd[3] = {w[0], w[1], w[2]};
    exp_ref(rd, Rr);
    exp_ref(wd, Rw);
    for (int k = 0; k < 9; ++k) REQUIRE(std::fabs(Rr[k] - Rw[k]) < 2e-5);
    // For pi < |r| < 2 pi the wrap is r (1 - 2 pi / |r|) (DESIGN.md).
    const double rn = std::sqrt(rd[0] * rd[0] + rd[1] * rd[1] + rd[2] * rd[2]);
    if (rn > 3.1416 && rn < 2.0 * M_PI) {
      for (int i = 0; i < 3; ++i) REQUIRE(std::fabs(w[i] - rd[i] * (1.0 - 2.0 * M_PI / rn)) < 2e-6);
    }
  }
  const float bad[3] = {INFINITY, 0.0f, 0.0f};
  float w[3];
  hk::so3_wrap(bad, w);
  CHECK(std::isnan(w[0]));
}

TEST_CASE("so3_mirror_lateral is F exp(r) M, an involution, with |out| <= pi", "[so3]") {
  std::mt19937 gen(9);
  std::uniform_real_distribution<float> angle(0.0f, 3.14f);
  for (int n = 0; n < kCases; ++n) {
    float r[3], m[3], back[3];
    random_r(gen, angle(gen), r);
    hk::so3_mirror_lateral(r, m);
    // exp(m) equals F exp(r) M, judged in double: row 0 and column 2 negated.
    double R[9], Rm[9];
    const double rd[3] = {r[0], r[1], r[2]}, md[3] = {m[0], m[1], m[2]};
    exp_ref(rd, R);
    exp_ref(md, Rm);
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 3; ++c) {
        const double want = R[3 * row + c] * (row == 0 ? -1.0 : 1.0) * (c == 2 ? -1.0 : 1.0);
        REQUIRE(std::fabs(Rm[3 * row + c] - want) < 2e-5);
      }
    REQUIRE(std::sqrt(md[0] * md[0] + md[1] * md[1] + md[2] * md[2]) <= 3.1415927);
    hk::so3_mirror_lateral(m, back);
    double Rb[9];
    const double bd[3] = {back[0], back[1], back[2]};
    exp_ref(bd, Rb);
    for (int k = 0; k < 9; ++k) REQUIRE(std::fabs(Rb[k] - R[k]) < 4e-5);
  }
}

TEST_CASE("so3 outputs are the same bits on every build", "[so3][golden]") {
  uint64_t h = 0xcbf29ce484222325ull;
  for (uint64_t i = 0; i < 5000; ++i) {
    float q[4], R[9], S[9], r[3], l[3], w[3], q2[4], RS[9];
    hk::rng_uniform_quat(17, 0, i, q);
    hk::quat_to_matrix(q, R);
    hk::rng_uniform_quat(17, 1, i, q2);
    r[0] = q2[1] * 9.0f;
    r[1] = q2[2] * 9.0f;
    r[2] = q2[3] * 9.0f;
    hk::so3_wrap(r, w);
    hk::so3_exp(w, S);
    hk::so3_mul(R, S, RS);
    hk::so3_log(RS, l);
    hk::matrix_to_quat(RS, q2);
    for (float v : RS) h = fnv1a(h, bits(v));
    for (float v : l) h = fnv1a(h, bits(v));
    for (float v : w) h = fnv1a(h, bits(v));
    for (float v : q2) h = fnv1a(h, bits(v));
    h = fnv1a(h, bits(hk::so3_geodesic_deg(R, RS)));
  }
  std::printf("so3 golden hash 0x%016llx\n", static_cast<unsigned long long>(h));
  CHECK(h == 0x3ce3fd06490149aaull);
}
