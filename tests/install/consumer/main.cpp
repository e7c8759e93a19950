// A tiny program that uses the installed package: one SDF and one rotation.
#include <cstdio>

#include "hbeo/kernels/sdf.h"
#include "hbeo/kernels/so3.h"

int main() {
  unsigned char mask[16 * 16] = {};
  for (int y = 5; y < 11; ++y)
    for (int x = 4; x < 12; ++x) mask[y * 16 + x] = 1;
  static unsigned char scratch[1 << 16];
  float sdf[16 * 16];
  if (hbeo::kernels::sdf_scratch_bytes(16, 16) > sizeof scratch) return 2;
  if (hbeo::kernels::sdf_f32_u8(mask, 16, 16, sdf, scratch, sizeof scratch) !=
      hbeo::Status::kOk)
    return 3;
  const float r[3] = {0.0f, 0.0f, 0.5f};
  float R[9];
  hbeo::kernels::so3_exp(r, R);
  std::printf("sdf(0,0)=%.3f R00=%.4f\n", sdf[0], R[0]);
  return (sdf[0] > 0.0f && sdf[8 * 16 + 8] < 0.0f) ? 0 : 1;
}
