// Signed field of a silhouette: hbeo's dispatched kernel against the same
// field from OpenCV (two precise distanceTransforms and a subtraction), and
// the Frobenius error e_R (paper eq. 5, eq:depth_error). One thread; the
// silhouette is a fixed bbox-fitted blob like the input adapter's crops.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "hbeo/kernels/isa.h"
#include "hbeo/kernels/sdf.h"
#if defined(HBEO_HAVE_OPENCV)
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#endif

using namespace hbeo::kernels;

namespace {

// A car-like silhouette: body rectangle plus a cabin ellipse, with a margin of
// n/16 pixels (the adapter pads the bounding box to a square).
std::vector<uint8_t> silhouette(int n) {
  std::vector<uint8_t> m(std::size_t(n) * n, 0);
  const float mg = float(n) / 16.0f;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float fx = float(x), fy = float(y);
      const bool body = fx >= mg && fx < n - mg && fy >= 0.45f * n && fy < 0.75f * n;
      const float ex = (fx - 0.5f * n) / (0.28f * n), ey = (fy - 0.45f * n) / (0.2f * n);
      const bool cabin = ex * ex + ey * ey <= 1.0f;
      const float wx0 = (fx - 0.25f * n) / (0.09f * n), wx1 = (fx - 0.75f * n) / (0.09f * n);
      const float wy = (fy - 0.75f * n) / (0.09f * n);
      const bool wheel = wx0 * wx0 + wy * wy <= 1.0f || wx1 * wx1 + wy * wy <= 1.0f;
      m[y * n + x] = (body || cabin || wheel) ? 1 : 0;
    }
  return m;
}

void run_hbeo(benchmark::State& state, int n, Isa isa) {
  if (!isa_force(isa)) {
    state.SkipWithError("variant not available");
    return;
  }
  const auto m = silhouette(n);
  std::vector<uint8_t> scratch(sdf_scratch_bytes(n, n));
  std::vector<float> out(m.size());
  for (auto _ : state) {
    const auto st = sdf_f32_u8(m.data(), n, n, out.data(), scratch.data(), scratch.size());
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

Isa best_isa() {
  const Isa order[] = {Isa::kAvx2, Isa::kNeon, Isa::kSse2, Isa::kScalar};
  for (Isa i : order)
    if (isa_available(i)) return i;
  return Isa::kScalar;
}

void BM_sdf_hbeo_64(benchmark::State& s) { run_hbeo(s, 64, best_isa()); }
void BM_sdf_hbeo_128(benchmark::State& s) { run_hbeo(s, 128, best_isa()); }
void BM_sdf_scalar_64(benchmark::State& s) { run_hbeo(s, 64, Isa::kScalar); }
void BM_sdf_sse2_64(benchmark::State& s) { run_hbeo(s, 64, Isa::kSse2); }
BENCHMARK(BM_sdf_hbeo_64)->Name("sdf/hbeo/64");
BENCHMARK(BM_sdf_hbeo_128)->Name("sdf/hbeo/128");
BENCHMARK(BM_sdf_scalar_64)->Name("sdf/scalar/64");
#if defined(__x86_64__)
BENCHMARK(BM_sdf_sse2_64)->Name("sdf/sse2/64");
#endif

#if defined(HBEO_HAVE_OPENCV)
void run_opencv(benchmark::State& state, int n) {
  cv::setNumThreads(1);
  const auto mv = silhouette(n);
  const cv::Mat m(n, n, CV_8U, const_cast<uint8_t*>(mv.data()));
  cv::Mat bg, obj, d_out, d_in, sdf;
  for (auto _ : state) {
    cv::compare(m, 0, bg, cv::CMP_EQ);
    cv::compare(m, 0, obj, cv::CMP_NE);
    cv::distanceTransform(bg, d_out, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    cv::distanceTransform(obj, d_in, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    cv::subtract(d_out, d_in, sdf);
    benchmark::DoNotOptimize(sdf.data);
    benchmark::ClobberMemory();
  }
}
void BM_sdf_opencv_64(benchmark::State& s) { run_opencv(s, 64); }
void BM_sdf_opencv_128(benchmark::State& s) { run_opencv(s, 128); }
BENCHMARK(BM_sdf_opencv_64)->Name("sdf/opencv/64");
BENCHMARK(BM_sdf_opencv_128)->Name("sdf/opencv/128");
#endif

void BM_sdf_error_64(benchmark::State& state) {
  isa_force(best_isa());
  const auto m = silhouette(64);
  std::vector<uint8_t> m2(m.size());
  for (int y = 0; y < 64; ++y)  // the same shape shifted by 2 pixels
    for (int x = 0; x < 64; ++x) m2[y * 64 + x] = x >= 2 ? m[y * 64 + x - 2] : 0;
  std::vector<uint8_t> scratch(sdf_scratch_bytes(64, 64));
  std::vector<float> a(m.size()), b(m.size());
  sdf_f32_u8(m.data(), 64, 64, a.data(), scratch.data(), scratch.size());
  sdf_f32_u8(m2.data(), 64, 64, b.data(), scratch.data(), scratch.size());
  for (auto _ : state) {
    float e = sdf_error_frobenius(a.data(), b.data(), 64 * 64);
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_sdf_error_64)->Name("sdf/error/64");

}  // namespace

BENCHMARK_MAIN();
