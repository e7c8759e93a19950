// Argument checks shared by every conv2d / fc variant: each public variant
// refuses (writes nothing) instead of reading or writing out of bounds.
#pragma once
#include <cstdint>

#include "hbeo/kernels/nn.h"

namespace hbeo::kernels {
namespace {

inline bool conv2d_args_ok(const Conv2dShape& s, const void* in,
                           const void* w, const void* out) {
  return ok(conv2d_f32_validate(s)) && in != nullptr && w != nullptr &&
         out != nullptr;
}

inline bool fc_args_ok(int in, int out, const void* x, const void* w,
                       const void* y) {
  return ok(fc_f32_validate(in, out)) && x != nullptr && w != nullptr &&
         y != nullptr;
}

}  // namespace
}  // namespace hbeo::kernels
