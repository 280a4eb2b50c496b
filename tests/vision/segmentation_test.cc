#include "vision/segmentation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "tests/vision/synthetic_detection.h"

namespace facetlab::vision {
namespace {

using testing::Camera;

// Pure noise, 2048 x 2048 (4.2 Mpx) with a gradient: no more false detections than 1 % of
// the 500 traces a photo of this size holds, i.e. <= 5.
TEST(Segmentation, FalseDetectionsOnPureNoise) {
  Camera c;
  c.width = c.height = 2048;
  c.gradient_e_per_px = 0.02;
  c.vignetting = 0.3;
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, {}), 9);
  const auto result = testing::detect(c, stored);
  std::printf("false detections on 4.2 Mpx of noise: %zu\n", result.traces.size());
  EXPECT_LE(result.traces.size(), 5u);
  // The background follows the glow: residual median ~ 0 over the image.
  cv::Mat sample;
  result.residual(cv::Rect(0, 0, 2048, 2048)).copyTo(sample);
  std::vector<float> v(sample.begin<float>(), sample.end<float>());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  EXPECT_NEAR(v[v.size() / 2], 0.0, 0.1 * testing::background_noise_e(c));
}

}  // namespace
}  // namespace facetlab::vision
