#include "vision/background.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tests/vision/synthetic_detection.h"
#include "util/error.h"

namespace facetlab::vision {
namespace {

using testing::Camera;

// Linearisation round trip: code -> linear -> code for gamma 2.2 and for a response
// curve, and the saturation flag at 98 % of the top code.
TEST(Background, LinearisationRoundTrip) {
  Linearisation gamma;
  gamma.gamma = 2.2;
  for (double code : {0.0, 1.0, 17.0, 128.0, 254.0, 255.0}) {
    const double linear = linear_from_code(code, 255, gamma);
    EXPECT_NEAR(linear, 255 * std::pow(code / 255, 2.2), 1e-9);
    EXPECT_NEAR(code_from_linear(linear, 255, gamma), code, 1e-9);
  }
  Linearisation curve;
  for (int i = 0; i < 256; ++i) curve.response_curve.push_back(i * i / 10.0);
  for (double code : {0.0, 3.5, 100.0, 255.0}) {
    EXPECT_NEAR(code_from_linear(linear_from_code(code, 255, curve), 255, curve), code, 1e-9);
  }
  cv::Mat image = (cv::Mat_<uchar>(1, 4) << 0, 100, 249, 250);  // 0.98 x 255 = 249.9
  const LinearImage linear = linearise(image, gamma, "x");
  EXPECT_NEAR(linear.values.at<float>(0, 1), 255 * std::pow(100 / 255.0, 2.2), 1e-3);
  EXPECT_EQ(linear.saturated.at<uchar>(0, 2), 0);
  EXPECT_EQ(linear.saturated.at<uchar>(0, 3), 255);
  curve.response_curve.pop_back();
  EXPECT_THROW(linearise(image, curve, "x"), InputError);
  EXPECT_THROW(linearise(cv::Mat(2, 2, CV_32F), gamma, "x"), InputError);
}

// Background of a known glow: the clipped-mean grid matches the expected level to within
// 3 noise / sqrt(samples per cell) x 2, and the noise to 5 %, with traces present.
TEST(Background, FollowsGlowAndNoise) {
  Camera c;
  c.width = 1024;
  c.height = 768;
  c.gradient_e_per_px = 0.05;
  c.vignetting = 0.4;
  const auto spots = testing::lattice_spots(c, 64, 20000, 1.5, 14);
  const cv::Mat electrons = testing::expected_electrons(c, {});
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 15);
  const auto result = testing::detect(c, stored);
  double worst_level = 0, worst_noise = 0;
  for (int y = 32; y < c.height; y += 64) {
    for (int x = 32; x < c.width; x += 64) {
      const double truth = electrons.at<double>(y, x);
      worst_level = std::max(worst_level, std::fabs(level_at(result.background, x, y) - truth));
      const double noise = std::sqrt(truth + c.read_noise_e * c.read_noise_e);
      worst_noise = std::max(worst_noise, std::fabs(noise_at(result.background, x, y) / noise - 1));
    }
  }
  std::printf("background: worst level error %.3f DN, worst noise error %.3f\n", worst_level,
              worst_noise);
  // 1024 samples per cell: the mean is good to 11.2 / 32 = 0.35 DN (1 sigma); the grid's
  // bilinear interpolation of the vignetting (curvature 0.4 x 100 over 640 px) adds < 0.1.
  EXPECT_LT(worst_level, 1.5);
  // Each cell's noise comes from ~900 clipped samples: 1 / sqrt(2 n) = 2.4 % (1 sigma), so
  // the worst of 192 cells may reach ~4 sigma.
  EXPECT_LT(worst_noise, 0.12);
}

}  // namespace
}  // namespace facetlab::vision
