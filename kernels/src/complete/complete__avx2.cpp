// AVX2 shape completion (complete_internal.h): the Gram's rank-n update in
// 4 x 16 register tiles, the block line's int8 sums 32 fine voxels per load,
// and the labels 8 voxels per vector through the per-pixel surface table.
// Built with -mavx2, never -mfma: the reference's bits.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "complete_internal.h"
#include "complete_simd.h"
#include "simd/avx2.h"

namespace hbeo::kernels {

void complete_rank_update__avx2(int d, int n, const float* AW, const float* W,
                                const uint8_t* idx, float* A) {
  rank_update_simd<VAvx2, 4, 2>(d, n, AW, W, idx, A);
}

namespace {

// Rows -> columns of an 8 x 8 float block (r[i] lane k -> r[k] lane i).
inline void transpose8(__m256 r[8]) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 s0 = _mm256_shuffle_ps(t0, t2, 0x44), s1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 s2 = _mm256_shuffle_ps(t1, t3, 0x44), s3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 s4 = _mm256_shuffle_ps(t4, t6, 0x44), s5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 s6 = _mm256_shuffle_ps(t5, t7, 0x44), s7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  r[0] = _mm256_permute2f128_ps(s0, s4, 0x20);
  r[1] = _mm256_permute2f128_ps(s1, s5, 0x20);
  r[2] = _mm256_permute2f128_ps(s2, s6, 0x20);
  r[3] = _mm256_permute2f128_ps(s3, s7, 0x20);
  r[4] = _mm256_permute2f128_ps(s0, s4, 0x31);
  r[5] = _mm256_permute2f128_ps(s1, s5, 0x31);
  r[6] = _mm256_permute2f128_ps(s2, s6, 0x31);
  r[7] = _mm256_permute2f128_ps(s3, s7, 0x31);
}

// The 16 blocks' int8 sums of 32 fine voxels x..x+31 of basis row j: the
// four fine rows widened to int16 and added, then adjacent pairs (vpmaddwd):
// exact integers, so any order gives the reference's sum.
inline void block_sums32(const int8_t* r0, const int8_t* r1, const int8_t* r2, const int8_t* r3,
                         __m256i* lo, __m256i* hi) {
  const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r0));
  const __m256i b1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r1));
  const __m256i b2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r2));
  const __m256i b3 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r3));
  auto wide_lo = [](__m256i b) { return _mm256_cvtepi8_epi16(_mm256_castsi256_si128(b)); };
  auto wide_hi = [](__m256i b) { return _mm256_cvtepi8_epi16(_mm256_extracti128_si256(b, 1)); };
  const __m256i sl = _mm256_add_epi16(_mm256_add_epi16(wide_lo(b0), wide_lo(b1)),
                                      _mm256_add_epi16(wide_lo(b2), wide_lo(b3)));
  const __m256i sh = _mm256_add_epi16(_mm256_add_epi16(wide_hi(b0), wide_hi(b1)),
                                      _mm256_add_epi16(wide_hi(b2), wide_hi(b3)));
  const __m256i ones = _mm256_set1_epi16(1);
  *lo = _mm256_madd_epi16(sl, ones);  // blocks 0..7 of the 32 voxels
  *hi = _mm256_madd_epi16(sh, ones);  // blocks 8..15
}

}  // namespace

void complete_block_line__avx2(const CompleteModel& m, int by, int bz, float* w, float* mean) {
  const int g = m.g, d = m.d;
  if (g % 32 != 0) {
    complete_block_line_ref(m, by, bz, w, mean);
    return;
  }
  const std::size_t n = std::size_t(g) * g * g;
  const std::size_t v0 = (std::size_t(2 * bz) * g + std::size_t(2 * by)) * g;
  const std::size_t gg = std::size_t(g) * g;
  const int d8 = d / 8 * 8;
  for (int x = 0; x < g; x += 32) {
    const int bx0 = x / 2;
    for (int j0 = 0; j0 < d8; j0 += 8) {
      __m256 lo[8], hi[8];
      for (int i = 0; i < 8; ++i) {
        const int j = j0 + i;
        const int8_t* r0 = m.basis + std::size_t(j) * n + v0 + std::size_t(x);
        __m256i sl, sh;
        block_sums32(r0, r0 + g, r0 + gg, r0 + gg + g, &sl, &sh);
        const __m256 sc = _mm256_set1_ps(m.scale[j] * 0.125f);
        lo[i] = _mm256_mul_ps(_mm256_cvtepi32_ps(sl), sc);
        hi[i] = _mm256_mul_ps(_mm256_cvtepi32_ps(sh), sc);
      }
      transpose8(lo);
      transpose8(hi);
      for (int b = 0; b < 8; ++b) {
        _mm256_storeu_ps(w + std::size_t(bx0 + b) * d + j0, lo[b]);
        _mm256_storeu_ps(w + std::size_t(bx0 + 8 + b) * d + j0, hi[b]);
      }
    }
    for (int j = d8; j < d; ++j) {
      const int8_t* r0 = m.basis + std::size_t(j) * n + v0 + std::size_t(x);
      __m256i sl, sh;
      block_sums32(r0, r0 + g, r0 + gg, r0 + gg + g, &sl, &sh);
      alignas(32) int32_t s[16];
      _mm256_store_si256(reinterpret_cast<__m256i*>(s), sl);
      _mm256_store_si256(reinterpret_cast<__m256i*>(s + 8), sh);
      const float sc = m.scale[j] * 0.125f;
      for (int b = 0; b < 16; ++b) w[std::size_t(bx0 + b) * d + j] = float(s[b]) * sc;
    }
  }
  complete_block_line_mean(m, by, bz, mean);
}

// Labels, 8 voxels (x) per vector, the 4 fine rows of a block row together
// so that each block's counts are summed in registers. Every voxel's label
// comes from the reference's float operations on its own values (the sums
// are integers): the same counts. Needs g % 16 == 0, a finite R and the
// table; else the reference.
Status complete_label__avx2(const float* crop_depth, const uint8_t* cls, int size, int g,
                            const float R[9], const CompleteAlign& a, CompleteLabels* out,
                            float* table) {
  if (!complete_detail::label_args_ok(crop_depth, cls, size, g, R, a, out))
    return Status::kInvalidArgument;
  bool r_finite = true;
  for (int i = 0; i < 9; ++i) r_finite = r_finite && complete_detail::finite(R[i]);
  if (table == nullptr || g % 16 != 0 || !r_finite ||
      !complete_detail::finite(a.center[0]) || !complete_detail::finite(a.center[1]) ||
      size > 46340)  // v * size + u stays in int32
    return complete_label_ref8(crop_depth, cls, size, g, R, a, out, nullptr);
  complete_detail::surface_table(crop_depth, cls, size * size, a, table);
  const int gc = g / 2;
  const float fs = float(size);
  const float k = fs / a.side;
  const float half = 0.5f * fs;
  const float fg = float(g);
  alignas(32) float c[kMaxGrid];
  for (int i = 0; i < g; ++i) c[i] = (float(i) + 0.5f) / fg - 0.5f;
  const __m256 vk = _mm256_set1_ps(k), vhalf = _mm256_set1_ps(half), vfs = _mm256_set1_ps(fs);
  const __m256 cx0 = _mm256_set1_ps(a.center[0]), cy0 = _mm256_set1_ps(a.center[1]);
  const __m256 vfg = _mm256_set1_ps(fg), zero = _mm256_setzero_ps();
  const __m256 r0 = _mm256_set1_ps(R[0]), r3 = _mm256_set1_ps(R[3]), r6 = _mm256_set1_ps(R[6]);
  const __m256 lo_free = _mm256_set1_ps(-0.5f), lo_occ = _mm256_set1_ps(0.25f),
               hi_occ = _mm256_set1_ps(1.5f);
  const __m256i vsize = _mm256_set1_epi32(size), vlast = _mm256_set1_epi32(size - 1);
  const __m256 inf = _mm256_set1_ps(__builtin_inff());
  constexpr int kMaxVec = kMaxGrid / 8;
  const int nv = g / 8;
  int32_t tot_occ = 0, tot_free = 0;
  for (int bz = 0; bz < gc; ++bz)
    for (int by = 0; by < gc; ++by) {
      __m256i n_occ[kMaxVec], n_free[kMaxVec];
      for (int i = 0; i < nv; ++i) n_occ[i] = n_free[i] = _mm256_setzero_si256();
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy) {
          const int z = 2 * bz + dz, y = 2 * by + dy;
          const __m256 ax = _mm256_set1_ps(R[1] * c[y] + R[2] * c[z]);
          const __m256 ay = _mm256_set1_ps(R[4] * c[y] + R[5] * c[z]);
          const __m256 az = _mm256_set1_ps(R[7] * c[y] + R[8] * c[z]);
          for (int i = 0; i < nv; ++i) {
            const __m256 cx = _mm256_load_ps(c + 8 * i);
            const __m256 qx = _mm256_add_ps(_mm256_mul_ps(r0, cx), ax);
            const __m256 qy = _mm256_add_ps(_mm256_mul_ps(r3, cx), ay);
            const __m256 qz = _mm256_add_ps(_mm256_mul_ps(r6, cx), az);
            const __m256 fu = _mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(qx, cx0), vk), vhalf);
            const __m256 fv = _mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(qy, cy0), vk), vhalf);
            const __m256 in = _mm256_and_ps(
                _mm256_and_ps(_mm256_cmp_ps(fu, zero, _CMP_GE_OQ), _mm256_cmp_ps(fu, vfs, _CMP_LT_OQ)),
                _mm256_and_ps(_mm256_cmp_ps(fv, zero, _CMP_GE_OQ), _mm256_cmp_ps(fv, vfs, _CMP_LT_OQ)));
            // Inside the crop 0 <= fu, fv < size: the truncation is the
            // reference's int(); outside, the lane is masked.
            const __m256 fu_in = _mm256_and_ps(in, fu), fv_in = _mm256_and_ps(in, fv);
            const __m256i u = _mm256_min_epi32(_mm256_cvttps_epi32(fu_in), vlast);
            const __m256i v = _mm256_min_epi32(_mm256_cvttps_epi32(fv_in), vlast);
            const __m256i p = _mm256_add_epi32(_mm256_mullo_epi32(v, vsize), u);
            const __m256 zs = _mm256_mask_i32gather_ps(inf, table, p, in, 4);
            const __m256 dzv = _mm256_mul_ps(_mm256_sub_ps(qz, zs), vfg);
            const __m256 is_free = _mm256_cmp_ps(dzv, lo_free, _CMP_LT_OQ);
            const __m256 is_occ = _mm256_and_ps(_mm256_cmp_ps(dzv, lo_occ, _CMP_GE_OQ),
                                                _mm256_cmp_ps(dzv, hi_occ, _CMP_LE_OQ));
            // All-ones lanes are -1: subtracting counts them.
            n_free[i] = _mm256_sub_epi32(n_free[i], _mm256_castps_si256(is_free));
            n_occ[i] = _mm256_sub_epi32(n_occ[i], _mm256_castps_si256(is_occ));
          }
        }
      // Adjacent x lanes are one block: 8 lanes -> 4 blocks per vector.
      uint8_t* po = out->n_occ + (std::size_t(bz) * gc + std::size_t(by)) * gc;
      uint8_t* pf = out->n_free + (std::size_t(bz) * gc + std::size_t(by)) * gc;
      for (int i = 0; i < nv; i += 2) {
        // hadd pairs within 128-bit halves: [A0 A1 B0 B1 | A2 A3 B2 B3].
        const __m256i so = _mm256_permute4x64_epi64(_mm256_hadd_epi32(n_occ[i], n_occ[i + 1]), 0xD8);
        const __m256i sf = _mm256_permute4x64_epi64(_mm256_hadd_epi32(n_free[i], n_free[i + 1]), 0xD8);
        alignas(32) int32_t o8[8], f8[8];
        _mm256_store_si256(reinterpret_cast<__m256i*>(o8), so);
        _mm256_store_si256(reinterpret_cast<__m256i*>(f8), sf);
        for (int b = 0; b < 8; ++b) {
          po[4 * i + b] = uint8_t(o8[b]);
          pf[4 * i + b] = uint8_t(f8[b]);
          tot_occ += o8[b];
          tot_free += f8[b];
        }
      }
    }
  out->occupied = tot_occ;
  out->free = tot_free;
  out->unknown = g * g * g - tot_occ - tot_free;
  return Status::kOk;
}

}  // namespace hbeo::kernels
