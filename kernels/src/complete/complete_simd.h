// Shared body of the SIMD rank-n updates (complete_internal.h), over the
// ISA's vector traits V (simd/<isa>.h): tiles of RB rows x CB vectors of the
// upper triangle stay in registers while every row of W passes over them, in
// t order. Element (j, k) sees A - AW[t][j] * w[k] for t = 0, 1, ...,
// the reference's operations in the reference's order, so the bits are the
// same; lanes of a diagonal tile below the diagonal are computed but not
// stored. Internal linkage so each ISA's copy keeps its own compile flags.
#pragma once
#include <cstddef>
#include <cstdint>

#include "complete_internal.h"

namespace hbeo::kernels {
namespace {

template <class V, int RB, int CB>
inline void rank_update_tile(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                             float* A, int j0, int k0) {
  using R = typename V::reg;
  constexpr int L = V::kLanes;
  R acc[RB][CB];
  for (int r = 0; r < RB; ++r)
    for (int c = 0; c < CB; ++c) acc[r][c] = V::loadu(A + std::size_t(j0 + r) * d + k0 + c * L);
  for (int t = 0; t < n; ++t) {
    const float* w = W + std::size_t(idx[t]) * d;
    const float* aw_t = AW + std::size_t(t) * d + j0;
    R wk[CB];
    for (int c = 0; c < CB; ++c) wk[c] = V::loadu(w + k0 + c * L);
    for (int r = 0; r < RB; ++r) {
      const R aw = V::set1(aw_t[r]);
      for (int c = 0; c < CB; ++c) acc[r][c] = V::sub(acc[r][c], V::mul(aw, wk[c]));
    }
  }
  if (k0 + 1 >= j0 + RB) {  // wholly on or above the diagonal
    for (int r = 0; r < RB; ++r)
      for (int c = 0; c < CB; ++c) V::storeu(A + std::size_t(j0 + r) * d + k0 + c * L, acc[r][c]);
    return;
  }
  // Lanes with k >= j take the new value, the others keep A's.
  for (int r = 0; r < RB; ++r)
    for (int c = 0; c < CB; ++c) {
      float* p = A + std::size_t(j0 + r) * d + k0 + c * L;
      const R kk = V::add(V::iota(), V::set1(float(k0 + c * L)));
      const R keep_new = V::gt(kk, V::set1(float(j0 + r) - 0.5f));
      V::storeu(p, V::select(keep_new, acc[r][c], V::loadu(p)));
    }
}

template <class V, int RB, int CB>
inline void rank_update_simd(int d, int n, const float* AW, const float* W, const uint8_t* idx,
                             float* A) {
  constexpr int L = V::kLanes, TW = CB * L;
  if (n <= 0) return;
  if (d % L != 0 || d % RB != 0) {
    complete_rank_update_ref(d, n, AW, W, idx, A);
    return;
  }
  // Row block j0: from the vector holding column j0, one vector wide until
  // the rest is whole tiles.
  for (int j0 = 0; j0 < d; j0 += RB) {
    int k0 = j0 / L * L;
    for (; k0 < d && (d - k0) % TW != 0; k0 += L)
      rank_update_tile<V, RB, 1>(d, n, AW, W, idx, A, j0, k0);
    for (; k0 < d; k0 += TW) rank_update_tile<V, RB, CB>(d, n, AW, W, idx, A, j0, k0);
  }
}

}  // namespace
}  // namespace hbeo::kernels
