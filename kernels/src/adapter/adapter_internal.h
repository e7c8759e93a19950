// Helpers shared by the input adapter (adapter.cpp) and the rectified crop
// (rectify.cpp): one definition each of a float's finiteness, floor and a
// pixel's depth, so both read a depth image the same way.
#pragma once
#include <cstdint>

#include "hbeo/kernels/adapter.h"

namespace hbeo::kernels::adapter_detail {

inline bool finitef(float x) { return x - x == 0.0f; }

// floor for |x| < 2^31 (bounded inputs only); no libm, no branch (the
// fractions the adapters floor are random).
inline int floor_i(float x) {
  const int i = static_cast<int>(x);
  return i - static_cast<int>(static_cast<float>(i) > x);
}

// Depth of pixel i in metres; <= 0 means invalid (also for NaN/Inf).
// Millimetres are converted as mm * 0.001f, so a uint16 image and the same
// values in metres give identical bits.
inline float depth_at(const DepthImage& img, int i) {
  if (img.depth_m) {
    const float d = img.depth_m[i];
    return (finitef(d) && d > 0.0f) ? d : -1.0f;
  }
  const uint16_t mm = img.depth_mm[i];
  return mm ? static_cast<float>(mm) * 0.001f : -1.0f;
}

}  // namespace hbeo::kernels::adapter_detail
