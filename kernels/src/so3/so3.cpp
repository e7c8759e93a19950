// SO(3) helpers (skeleton).
#include "hbeo/kernels/so3.h"

namespace hbeo::kernels {

void so3_exp(const float[3], float R[9]) { for (int i = 0; i < 9; ++i) R[i] = (i % 4 == 0) ? 1.0f : 0.0f; }
void so3_log(const float[9], float r[3]) { r[0] = r[1] = r[2] = 0.0f; }
void so3_mul(const float[9], const float[9], float AB[9]) { for (int i = 0; i < 9; ++i) AB[i] = 0.0f; }
void so3_transpose(const float A[9], float At[9]) { for (int i = 0; i < 9; ++i) At[i] = A[i]; }
void so3_apply(const float[9], const float p[3], float out[3]) { for (int i = 0; i < 3; ++i) out[i] = p[i]; }
float so3_geodesic_deg(const float[9], const float[9]) { return 0.0f; }
void quat_to_matrix(const float[4], float R[9]) { for (int i = 0; i < 9; ++i) R[i] = (i % 4 == 0) ? 1.0f : 0.0f; }
void matrix_to_quat(const float[9], float q[4]) { q[0] = 1.0f; q[1] = q[2] = q[3] = 0.0f; }
void so3_wrap(const float r[3], float out[3]) { for (int i = 0; i < 3; ++i) out[i] = r[i]; }

}  // namespace hbeo::kernels
