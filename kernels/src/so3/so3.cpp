// SO(3) on plain float arrays (row-major 3x3). Angles come from atan2 of a
// sine-like and a cosine-like quantity, never from acos of a trace, so they
// are accurate to float rounding at 0 and at pi alike.
#include "hbeo/kernels/so3.h"

#include <cstdint>

#include "hbeo/kernels/detmath.h"

namespace hbeo::kernels {
namespace {

constexpr float kPi = 3.14159274101257324f;
constexpr float kRadToDeg = 57.2957795130823209f;
constexpr float kTaylorAngle = 1e-4f;  // below it, theta^4 terms are under float eps

inline float dot3(const float a[3], const float b[3]) {
  return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2];
}

}  // namespace

void so3_exp(const float r[3], float R[9]) {
  const float x = r[0], y = r[1], z = r[2];
  const float t2 = dot3(r, r);
  const float t = sqrt_f32(t2);
  // R = cos(t) I + A [r]x + B r r^T with A = sin(t)/t, B = (1 - cos t)/t^2.
  float a, b, c;
  if (t < kTaylorAngle) {
    a = 1.0f - t2 * (1.0f / 6.0f);
    b = 0.5f - t2 * (1.0f / 24.0f);
    c = 1.0f - 0.5f * t2;
  } else {
    // Half-angle forms: 1 - cos t = 2 sin^2(t/2) has no cancellation at small t.
    float sh, ch;
    sincos_f32(0.5f * t, &sh, &ch);
    const float q = sh / (0.5f * t);
    a = q * ch;  // sin t / t = 2 sin(t/2) cos(t/2) / t
    b = 0.5f * q * q;
    c = 1.0f - 2.0f * sh * sh;
  }
  R[0] = c + b * x * x;
  R[1] = b * x * y - a * z;
  R[2] = b * x * z + a * y;
  R[3] = b * x * y + a * z;
  R[4] = c + b * y * y;
  R[5] = b * y * z - a * x;
  R[6] = b * x * z - a * y;
  R[7] = b * y * z + a * x;
  R[8] = c + b * z * z;
}

void so3_log(const float R[9], float r[3]) {
  // Through the quaternion: Shepperd's branch choice keeps the axis accurate
  // near pi, and theta = 2 atan2(|v|, w) is accurate near 0.
  float q[4];
  matrix_to_quat(R, q);
  const float n = sqrt_f32((q[1] * q[1] + q[2] * q[2]) + q[3] * q[3]);
  float f;
  if (n > 0.0f) {
    f = 2.0f * atan2_f32(n, q[0]) / n;
  } else {
    f = 2.0f;  // limit of 2 atan2(n, w) / n as n -> 0 with w = 1
  }
  r[0] = q[1] * f;
  r[1] = q[2] * f;
  r[2] = q[3] * f;
}

void so3_mul(const float A[9], const float B[9], float AB[9]) {
  float m[9];  // local copy: AB may alias A or B
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      m[3 * i + j] = (A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j]) + A[3 * i + 2] * B[6 + j];
    }
  }
  for (int k = 0; k < 9; ++k) AB[k] = m[k];
}

void so3_transpose(const float A[9], float At[9]) {
  const float m[9] = {A[0], A[3], A[6], A[1], A[4], A[7], A[2], A[5], A[8]};
  for (int k = 0; k < 9; ++k) At[k] = m[k];
}

void so3_apply(const float R[9], const float p[3], float out[3]) {
  const float p0 = p[0], p1 = p[1], p2 = p[2];  // out may alias p
  out[0] = (R[0] * p0 + R[1] * p1) + R[2] * p2;
  out[1] = (R[3] * p0 + R[4] * p1) + R[5] * p2;
  out[2] = (R[6] * p0 + R[7] * p1) + R[8] * p2;
}

float so3_geodesic_deg(const float A[9], const float B[9]) {
  // M = A^T B. Its angle is atan2(|axial(M)|, (tr M - 1)/2): the same as
  // arccos((tr M - 1)/2) in exact arithmetic, but well conditioned at 0 and pi.
  // M^T = B^T A is formed with the same products in the same order, so the
  // result is exactly symmetric in (A, B).
  float m[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      m[3 * i + j] = (A[i] * B[j] + A[3 + i] * B[3 + j]) + A[6 + i] * B[6 + j];
    }
  }
  const float vx = m[7] - m[5], vy = m[2] - m[6], vz = m[3] - m[1];
  const float s2 = sqrt_f32((vx * vx + vy * vy) + vz * vz);  // 2 sin(theta)
  const float c2 = ((m[0] + m[4]) + m[8]) - 1.0f;            // 2 cos(theta)
  float deg = atan2_f32(s2, c2) * kRadToDeg;
  if (!(deg >= 0.0f)) deg = deg != deg ? deg : 0.0f;  // NaN stays NaN
  if (deg > 180.0f) deg = 180.0f;
  return deg;
}

void quat_to_matrix(const float q[4], float R[9]) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float n = ((w * w + x * x) + y * y) + z * z;
  // 2/|q|^2 instead of 2: a slightly non-unit q still gives a rotation.
  const float s = n > 0.0f ? 2.0f / n : 0.0f;
  const float xs = x * s, ys = y * s, zs = z * s;
  const float wx = w * xs, wy = w * ys, wz = w * zs;
  const float xx = x * xs, xy = x * ys, xz = x * zs;
  const float yy = y * ys, yz = y * zs, zz = z * zs;
  R[0] = 1.0f - (yy + zz);
  R[1] = xy - wz;
  R[2] = xz + wy;
  R[3] = xy + wz;
  R[4] = 1.0f - (xx + zz);
  R[5] = yz - wx;
  R[6] = xz - wy;
  R[7] = yz + wx;
  R[8] = 1.0f - (xx + yy);
}

void matrix_to_quat(const float R[9], float q[4]) {
  // Shepperd (1978): take the square root of the largest of 4w^2, 4x^2, 4y^2,
  // 4z^2 so that the divisor is never small.
  const float t = (R[0] + R[4]) + R[8];
  float w, x, y, z;
  if (t >= R[0] && t >= R[4] && t >= R[8]) {
    const float s = 2.0f * sqrt_f32(1.0f + t);  // 4w
    w = 0.25f * s;
    x = (R[7] - R[5]) / s;
    y = (R[2] - R[6]) / s;
    z = (R[3] - R[1]) / s;
  } else if (R[0] >= R[4] && R[0] >= R[8]) {
    const float s = 2.0f * sqrt_f32(((1.0f + R[0]) - R[4]) - R[8]);  // 4x
    w = (R[7] - R[5]) / s;
    x = 0.25f * s;
    y = (R[1] + R[3]) / s;
    z = (R[2] + R[6]) / s;
  } else if (R[4] >= R[8]) {
    const float s = 2.0f * sqrt_f32(((1.0f + R[4]) - R[0]) - R[8]);  // 4y
    w = (R[2] - R[6]) / s;
    x = (R[1] + R[3]) / s;
    y = 0.25f * s;
    z = (R[5] + R[7]) / s;
  } else {
    const float s = 2.0f * sqrt_f32(((1.0f + R[8]) - R[0]) - R[4]);  // 4z
    w = (R[3] - R[1]) / s;
    x = (R[2] + R[6]) / s;
    y = (R[5] + R[7]) / s;
    z = 0.25f * s;
  }
  const float n = sqrt_f32(((w * w + x * x) + y * y) + z * z);
  float inv = n > 0.0f ? 1.0f / n : 0.0f;
  if (w < 0.0f) inv = -inv;  // the w >= 0 cover of the double cover
  q[0] = w * inv;
  q[1] = x * inv;
  q[2] = y * inv;
  q[3] = z * inv;
  if (!(n > 0.0f)) {  // not a rotation (e.g. all zeros): identity, never NaN from 0/0
    q[0] = 1.0f;
    q[1] = q[2] = q[3] = 0.0f;
  }
}

void so3_wrap(const float r[3], float out[3]) {
  const float t = sqrt_f32(dot3(r, r));
  if (t <= kPi) {
    out[0] = r[0];
    out[1] = r[1];
    out[2] = r[2];
    return;
  }
  if (!(t <= 0x1p24f)) {  // NaN, inf, or no meaningful phase left in float
    const float bad = t - t;  // NaN for NaN/inf input, 0 otherwise
    out[0] = bad;
    out[1] = bad;
    out[2] = bad;
    return;
  }
  // phi = t - 2 pi k in [-pi, pi] (Cody-Waite with 2 pi split in three parts,
  // exact products for k < 2^13); out = r phi / t is the same rotation.
  constexpr float k2Pi1 = 6.28125f;
  constexpr float k2Pi2 = 1.93500518798828125e-3f;
  constexpr float k2Pi3 = 3.01991598195675286e-7f;
  const float k = static_cast<float>(static_cast<int32_t>(t * 0.159154943091895336f + 0.5f));
  float phi = ((t - k * k2Pi1) - k * k2Pi2) - k * k2Pi3;
  if (phi > kPi) phi = kPi;
  if (phi < -kPi) phi = -kPi;
  const float f = phi / t;
  out[0] = r[0] * f;
  out[1] = r[1] * f;
  out[2] = r[2] * f;
}

void so3_mirror_lateral(const float r[3], float out[3]) {
  float R[9];
  so3_exp(r, R);
  for (int c = 0; c < 3; ++c) R[c] = -R[c];                          // F: row 0
  for (int row = 0; row < 3; ++row) R[3 * row + 2] = -R[3 * row + 2];  // M: column 2
  so3_log(R, out);
}

}  // namespace hbeo::kernels
