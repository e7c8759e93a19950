// Internal helpers of the runtime's units, and the seam between the
// estimator and its optional XNNPACK network.
#pragma once
#include <cstddef>

#include "hbeo/kernels/status.h"
#include "hbeo/model.h"

namespace hbeo::detail {

// NaN and +-Inf fail x - x == 0 (no libm isfinite on the target path).
inline bool finite(float x) { return (x - x) == 0.0f; }

// An option the composing unit refuses: *why names it.
inline Status refuse(const char** why, const char* text) {
  *why = text;
  return Status::kInvalidArgument;
}

// Stable insertion sort, the highest key(x) first (equal keys keep their
// order): how a phase re-ranks the top k (the completion's residuals, the
// selection's exemplar scores). No allocation, no libc.
template <class T, class Key>
void sort_desc_stable(T* a, int n, Key key) {
  for (int i = 1; i < n; ++i) {
    const T v = a[i];
    int j = i;
    while (j > 0 && key(v) > key(a[j - 1])) {
      a[j] = a[j - 1];
      --j;
    }
    a[j] = v;
  }
}

// Bytes the XNNPACK network needs in the arena (an upper bound: XNNPACK's
// packing is CPU-dependent); 0 when this build has no XNNPACK.
std::size_t xnn_net_bytes(const ModelDesc& m);
// Creates and sets up one operator per layer in mem, bound to the fixed
// buffers: layer i reads outs[i - 1] (input for i = 0) and writes outs[i]
// (the last one is the head). *net points into mem.
Status xnn_net_init(void* mem, std::size_t bytes, const ModelDesc& m,
                    const float* input, float* const* outs, void** net, std::size_t* used);
Status xnn_net_run(void* net);
void xnn_net_release(void* net);

}  // namespace hbeo::detail
