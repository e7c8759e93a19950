// Depth agreement kernels (depth.h).
#include "hbeo/kernels/depth.h"

#include <cstring>

namespace hbeo::kernels {

// Both loops branch per pixel: silhouettes and masks come in runs, so the
// branches predict well, and that measured faster than a select-and-min
// chain (whose min carries a dependency from pixel to pixel) or a
// branch-free index pass before the divisions.
float render_near_depth(const uint8_t* sil, const float* depth, int px) {
  float zmin = __builtin_inff();
  for (int p = 0; p < px; ++p)
    if (sil[p] != 0 && depth[p] < zmin) zmin = depth[p];
  return zmin;
}

int depth_differences(const float* crop_depth, const uint8_t* crop_mask, const uint8_t* sil,
                      const float* depth, int px, float z_near, float side, float* diff) {
  int n = 0;
  for (int p = 0; p < px; ++p) {
    if (sil[p] == 0 || crop_mask[p] == 0) continue;
    diff[n++] = crop_depth[p] - normalized_depth(depth[p], z_near, side);
  }
  return n;
}

namespace {

// Float bits -> an unsigned key in the same order (negatives reversed).
inline uint32_t order_key(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return (b & 0x80000000u) != 0 ? ~b : (b | 0x80000000u);
}

inline float key_float(uint32_t k) {
  const uint32_t b = (k & 0x80000000u) != 0 ? (k & 0x7FFFFFFFu) : ~k;
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// The keys live in the caller's float storage; every access goes through
// memcpy, so no float and uint32 lvalues ever alias.
inline uint32_t load_key(const float* v, int i) {
  uint32_t k;
  std::memcpy(&k, v + i, sizeof k);
  return k;
}
inline void store_key(float* v, int i, uint32_t k) { std::memcpy(v + i, &k, sizeof k); }

}  // namespace

float nth_smallest_f32(float* v, int n, int k) {
  for (int i = 0; i < n; ++i) store_key(v, i, order_key(v[i]));
  int m = n;  // candidates left: keys 0..m, all with the digits chosen so far
  for (int shift = 24; shift >= 0 && m > 1; shift -= 8) {
    int count[256];
    for (int b = 0; b < 256; ++b) count[b] = 0;
    for (int i = 0; i < m; ++i) ++count[(load_key(v, i) >> shift) & 0xFFu];
    // The digit whose bucket holds rank k; k becomes the rank inside it.
    int digit = 0;
    while (k >= count[digit]) {
      k -= count[digit];
      ++digit;
    }
    int j = 0;
    for (int i = 0; i < m; ++i) {
      const uint32_t key = load_key(v, i);
      store_key(v, j, key);
      j += int(((key >> shift) & 0xFFu) == uint32_t(digit));
    }
    m = j;
  }
  // One candidate left, or every digit chosen: the candidates are equal keys.
  return key_float(load_key(v, 0));
}

}  // namespace hbeo::kernels
