// The signed field against OpenCV: d_out = distanceTransform of the background
// (zero pixels = object), d_in = distanceTransform of the object, both
// DIST_L2 with DIST_MASK_PRECISE (Felzenszwalb's exact algorithm in OpenCV).
// Tolerance: OpenCV returns sqrt of the exact integer squared distance as a
// float, as we do, so both sides are required to match bit for bit (tolerance
// zero); the test reports the largest difference if they ever do not.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "hbeo/kernels/sdf.h"

using namespace hbeo;
using namespace hbeo::kernels;

namespace {

// The signed field with two precise distance transforms and a subtraction.
cv::Mat opencv_sdf(const cv::Mat& mask01) {
  cv::Mat bg = (mask01 == 0);  // 255 on background: distance to the object
  cv::Mat obj = (mask01 != 0);
  cv::Mat d_out, d_in;
  cv::distanceTransform(bg, d_out, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  cv::distanceTransform(obj, d_in, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  return d_out - d_in;
}

}  // namespace

TEST_CASE("sdf_f32_u8 matches OpenCV distanceTransform on both sides", "[sdf][opencv]") {
  std::mt19937 rng(2024);
  int compared = 0;
  float worst = 0.0f;
  for (int t = 0; t < 1000; ++t) {
    const int w = 1 + int(rng() % 70), h = 1 + int(rng() % 70);
    cv::Mat m(h, w, CV_8U, cv::Scalar(0));
    const int kind = int(rng() % 3);
    if (kind == 0) {
      std::bernoulli_distribution b(0.01 + 0.98 * (rng() % 100) / 100.0);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = b(rng) ? 1 : 0;
    } else if (kind == 1) {
      cv::ellipse(m, cv::Point(int(rng() % w), int(rng() % h)),
                  cv::Size(1 + int(rng() % w), 1 + int(rng() % h)), double(rng() % 180), 0, 360,
                  cv::Scalar(1), cv::FILLED);
    } else {
      m.at<uint8_t>(int(rng() % h), int(rng() % w)) = 1;
    }
    const int n_obj = cv::countNonZero(m);
    if (n_obj == 0 || n_obj == w * h) continue;
    std::vector<uint8_t> scratch(sdf_scratch_bytes(w, h));
    std::vector<float> ours(std::size_t(w) * h);
    REQUIRE(sdf_f32_u8(m.data, w, h, ours.data(), scratch.data(), scratch.size()) == Status::kOk);
    const cv::Mat ref = opencv_sdf(m);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float a = ours[y * w + x], b = ref.at<float>(y, x);
        worst = std::fmax(worst, std::fabs(a - b));
        INFO("case " << t << " " << w << "x" << h << " at " << x << "," << y);
        REQUIRE(std::memcmp(&a, &b, 4) == 0);
      }
    ++compared;
  }
  INFO("largest |ours - opencv| " << worst);
  CHECK(worst == 0.0f);
  CHECK(compared > 900);
}
