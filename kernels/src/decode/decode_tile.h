// Shared body of the SIMD shape-decode variants (decode.h), over the ISA's
// vector traits V (simd/<isa>.h): vectors run across voxels, j stays the
// outer-to-inner sum order of the reference.
// Internal linkage so each ISA's copy keeps its own compile flags.
#pragma once
#include <cstddef>
#include <cstdint>

namespace hbeo::kernels {
namespace {

inline bool decode_args_ok(int d, int n_vox, const int8_t* basis,
                           const float* scale, const float* coeff,
                           const float* out) {
  return d >= 1 && n_vox >= 1 && d <= (1 << 16) && n_vox <= (1 << 24) &&
         int64_t{d} * n_vox <= (int64_t{1} << 31) - 1 && basis != nullptr &&
         scale != nullptr && coeff != nullptr && out != nullptr;
}

// NB vectors of voxels from v0; acc = mean, then acc = acc + b * c_j, j up.
template <class V, int NB>
inline void decode_block(int d, int n_vox, const int8_t* basis,
                         const float* scale, const float* mean,
                         const float* coeff, float* out, int v0) {
  using R = typename V::reg;
  R acc[NB];
  for (int nb = 0; nb < NB; ++nb) {
    acc[nb] = mean != nullptr ? V::loadu(mean + v0 + nb * V::kLanes) : V::zero();
  }
  const int8_t* bp = basis + v0;
  for (int j = 0; j < d; ++j) {
    const R c = V::set1(scale[j] * coeff[j]);
    for (int nb = 0; nb < NB; ++nb) {
      acc[nb] = V::add(acc[nb], V::mul(V::load_s8(bp + nb * V::kLanes), c));
    }
    bp += n_vox;
  }
  for (int nb = 0; nb < NB; ++nb) V::storeu(out + v0 + nb * V::kLanes, acc[nb]);
}

template <class V, int NB>
inline void decode_simd(int d, int n_vox, const int8_t* basis,
                        const float* scale, const float* mean,
                        const float* coeff, float* out) {
  if (!decode_args_ok(d, n_vox, basis, scale, coeff, out)) return;
  constexpr int kBig = NB * V::kLanes;
  const int big_end = n_vox / kBig * kBig;
  const int vec_end = n_vox / V::kLanes * V::kLanes;
  for (int v = 0; v < big_end; v += kBig) {
    decode_block<V, NB>(d, n_vox, basis, scale, mean, coeff, out, v);
  }
  for (int v = big_end; v < vec_end; v += V::kLanes) {
    decode_block<V, 1>(d, n_vox, basis, scale, mean, coeff, out, v);
  }
  for (int v = vec_end; v < n_vox; ++v) {
    float acc = mean != nullptr ? mean[v] : 0.0f;
    for (int j = 0; j < d; ++j) {
      const float c = scale[j] * coeff[j];
      acc = acc + static_cast<float>(basis[static_cast<ptrdiff_t>(j) * n_vox + v]) * c;
    }
    out[v] = acc;
  }
}

}  // namespace
}  // namespace hbeo::kernels
