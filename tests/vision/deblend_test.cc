#include "vision/deblend.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vision/detector_planes_fixture.h"

namespace facetlab::vision {
namespace {

using testing::point_gaussians;

// A point-symmetric spot with a falling profile is its own template (inside the patch's
// border, where the mirrored sample still has both bilinear neighbours).
TEST(Deblend, SymmetricSpotIsItsOwnTemplate) {
  const cv::Mat light = point_gaussians({21, 21}, {{1000, 10, 10, 1.5}});
  const cv::Mat window(light.size(), CV_8U, cv::Scalar(1));
  const cv::Mat t = detail::symmetric_template(light, window, {10, 10});
  for (int y = 1; y < 20; ++y) {
    for (int x = 1; x < 20; ++x) {
      EXPECT_NEAR(t.at<float>(y, x), light.at<float>(y, x), 1e-3) << x << ", " << y;
    }
  }
}

// Of two touching spots, each one's template leaves out the other's peak (its mirror image
// there is dark), and nothing lies outside the window.
TEST(Deblend, TemplateLeavesOutTheNeighboursPeak) {
  const cv::Mat light = point_gaussians({32, 21}, {{1000, 10, 10, 1.5}, {1000, 17, 10, 1.5}});
  cv::Mat window(light.size(), CV_8U, cv::Scalar(1));
  window(cv::Rect(0, 0, 32, 3)).setTo(0);
  const cv::Mat t = detail::symmetric_template(light, window, {10, 10});
  EXPECT_NEAR(t.at<float>(10, 10), light.at<float>(10, 10), 1e-3);
  EXPECT_LT(t.at<float>(10, 17), 1.0);
  EXPECT_EQ(cv::countNonZero(t(cv::Rect(0, 0, 32, 3))), 0);
  // Never more than the light, never negative.
  for (int y = 0; y < t.rows; ++y) {
    for (int x = 0; x < t.cols; ++x) {
      EXPECT_LE(t.at<float>(y, x), light.at<float>(y, x));
      EXPECT_GE(t.at<float>(y, x), 0.0f);
    }
  }
}

}  // namespace
}  // namespace facetlab::vision
