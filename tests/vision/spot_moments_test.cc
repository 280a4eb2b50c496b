#include "vision/spot_moments.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/vision/detector_planes_fixture.h"
#include "tests/vision/synthetic_photo.h"

namespace facetlab::vision {
namespace {

using testing::PlanesFixture;

// A noise-free pixel-integrated Gaussian spot (sigma 1.5 px, flux 10^4 DN) off the pixel
// grid: the windowed moments find its centre to 0.01 px, its flux to 1 % and its second
// moments to 5 % (sigma^2 plus the pixel's 1/12).
TEST(SpotMoments, NoiseFreeGaussianSpot) {
  const double u = 20.3, v = 19.6, sigma = 1.5, flux = 1e4;
  cv::Mat light(40, 40, CV_32F);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      light.at<float>(y, x) = static_cast<float>(flux * testing::pixel_fraction(u, sigma, x) *
                                                 testing::pixel_fraction(v, sigma, y));
    }
  }
  PlanesFixture f(light, 1.0);
  const detail::Component c = f.component_above(5.0);
  const detail::RegionSummary summary = detail::summarise(f.planes, c.pixels);
  EXPECT_EQ(summary.peak_pixel, cv::Point(20, 20));
  EXPECT_EQ(summary.saturated_px, 0);
  const double radius = detail::moments_radius(summary, 2.0, false);
  EXPECT_GE(radius, 2.5 * summary.size_sigma_px);

  detail::TraceImage image;
  const cv::Rect patch = detail::grown_window(f.planes, c, 8, &image.window);
  image.values = f.residual(patch);
  image.origin = patch.tl();
  Trace t;
  t.u = summary.centroid_u;
  t.v = summary.centroid_v;
  ASSERT_TRUE(detail::windowed_moments(f.planes, image, radius, &t));
  EXPECT_NEAR(t.u, u, 0.01);
  EXPECT_NEAR(t.v, v, 0.01);
  EXPECT_NEAR(t.flux / flux, 1.0, 0.01);
  const double expected_m = sigma * sigma + 1.0 / 12;
  EXPECT_NEAR(t.m_uu / expected_m, 1.0, 0.05);
  EXPECT_NEAR(t.m_vv / expected_m, 1.0, 0.05);
  EXPECT_NEAR(t.m_uv, 0.0, 0.01);
  EXPECT_GT(t.sigma_u_px, 0.0);
  EXPECT_EQ(t.method, CentroidMethod::kMoments);
}

// No light in the window: the moments fail and leave the trace as it was.
TEST(SpotMoments, DarkWindowFails) {
  PlanesFixture f(cv::Mat::zeros(20, 20, CV_32F), 1.0);
  detail::TraceImage image;
  image.values = f.residual;
  image.window = cv::Mat::ones(20, 20, CV_8U);
  Trace t;
  t.u = t.v = 10;
  EXPECT_FALSE(detail::windowed_moments(f.planes, image, 4.0, &t));
  EXPECT_EQ(t.u, 10);
  EXPECT_EQ(t.flux, 0);
}

}  // namespace
}  // namespace facetlab::vision
