#include "vision/gaussian_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/vision/detector_planes_fixture.h"
#include "tests/vision/synthetic_detection.h"
#include "util/math.h"

namespace facetlab::vision {
namespace {

using testing::Camera;
using testing::PlanesFixture;
using testing::point_gaussians;
using testing::Spot;

// Peak 5x full well: the core clips; the centre (moments with the clipped pixels, a
// symmetric spot clipped symmetrically) must stay within 0.1 px of the truth (mean bias
// over 64 spots) and each within 0.2 px; the flank fit fills in the flux.
TEST(GaussianFit, SaturatedSpotsCentroidBias) {
  Camera c;
  c.width = c.height = 256;
  const double full_well_e = 65535 * c.gain_e_per_dn;
  Spot unit{0, 0, 1.0, 1.5};
  const auto spots = testing::lattice_spots(c, 32, 5 * full_well_e / testing::peak_e(unit), 1.5, 5);
  const cv::Mat stored = testing::expose(c, testing::expected_electrons(c, spots), 6);
  const auto result = testing::detect(c, stored);
  const auto matches = testing::match(spots, result);
  double bias_u = 0, bias_v = 0, flux_ratio = 0;
  for (std::size_t i = 0; i < spots.size(); ++i) {
    ASSERT_LT(matches[i].distance, 0.2) << i;
    EXPECT_TRUE(matches[i].trace->saturated);
    EXPECT_EQ(matches[i].trace->method, CentroidMethod::kSaturatedMoments);
    bias_u += matches[i].trace->u - spots[i].u;
    bias_v += matches[i].trace->v - spots[i].v;
    flux_ratio += matches[i].trace->flux / (spots[i].flux_e / c.gain_e_per_dn);
  }
  bias_u /= spots.size();
  bias_v /= spots.size();
  flux_ratio /= spots.size();
  std::printf("saturated: bias (%.4f, %.4f) px, flux ratio %.4f\n", bias_u, bias_v, flux_ratio);
  EXPECT_LT(std::hypot(bias_u, bias_v), 0.1);
  // The model fills the clipped core: flux within 5 % (a Gaussian truth, a Gaussian model).
  EXPECT_NEAR(flux_ratio, 1.0, 0.05);
  EXPECT_EQ(result.traces.size(), spots.size());
}

// Two touching noise-free circular Gaussians (the blend model exactly, 2 sigma apart and
// of different heights): the joint fit recovers both centres to 1e-4 px, and the fluxes
// (the data shared out by the fitted models) to 1 %.
TEST(GaussianFit, BlendOfTwoExactGaussians) {
  const std::vector<testing::PointGaussian> truth = {{1000, 20.2, 20.4, 1.8},
                                                     {600, 23.9, 21.1, 1.6}};
  PlanesFixture f(point_gaussians({48, 40}, truth), 1.0);
  const detail::Component c = f.component_above(5.0);
  // Start from the pixels nearest the truth, as the split's regions and summaries would.
  std::vector<detail::RegionSummary> summaries(2);
  std::vector<std::vector<cv::Point>> regions(2);
  for (const cv::Point& p : c.pixels) {
    const double d0 = std::hypot(p.x - truth[0].u, p.y - truth[0].v);
    const double d1 = std::hypot(p.x - truth[1].u, p.y - truth[1].v);
    regions[d0 < d1 ? 0 : 1].push_back(p);
  }
  for (int k = 0; k < 2; ++k) summaries[k] = detail::summarise(f.planes, regions[k]);
  std::vector<Trace> traces;
  ASSERT_TRUE(detail::fit_blend(f.planes, c, summaries, regions, c.box, &traces));
  ASSERT_EQ(traces.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const double flux = 2 * kPi * truth[k].amplitude * truth[k].sigma_px * truth[k].sigma_px;
    EXPECT_NEAR(traces[k].u, truth[k].u, 1e-4) << k;
    EXPECT_NEAR(traces[k].v, truth[k].v, 1e-4) << k;
    EXPECT_NEAR(traces[k].m_uu, truth[k].sigma_px * truth[k].sigma_px, 1e-3) << k;
    EXPECT_NEAR(traces[k].flux / flux, 1.0, 0.01) << k;
    EXPECT_EQ(traces[k].method, CentroidMethod::kBlendFit);
    EXPECT_TRUE(traces[k].blended);
  }
}

// A noise-free elliptical Gaussian clipped at a third of its peak: the flank fit recovers
// its centre to 1e-4 px and its second moments to 1e-3 px^2, and the model fills in the
// clipped core's flux to 1 %.
TEST(GaussianFit, ClippedEllipticalGaussian) {
  const double amplitude = 3000, u = 24.3, v = 19.8;
  const double m_uu = 4.0, m_vv = 2.25, m_uv = 0.8;  // covariance, px^2
  const double det = m_uu * m_vv - m_uv * m_uv;
  const double a = m_vv / det, b = -m_uv / det, cc = m_uu / det;  // its inverse
  cv::Mat light(40, 48, CV_32F);
  for (int y = 0; y < light.rows; ++y) {
    for (int x = 0; x < light.cols; ++x) {
      const double dx = x - u, dy = y - v;
      light.at<float>(y, x) = static_cast<float>(
          amplitude * std::exp(-0.5 * (a * dx * dx + 2 * b * dx * dy + cc * dy * dy)));
    }
  }
  PlanesFixture f(light, 1.0);
  const detail::Component c = f.component_above(5.0);
  f.saturate_above(static_cast<float>(amplitude / 3));
  const detail::RegionSummary summary = detail::summarise(f.planes, c.pixels);
  ASSERT_GT(summary.saturated_px, 0);
  detail::TraceImage image;
  const cv::Rect patch = detail::grown_window(f.planes, c, 4, &image.window);
  image.values = f.residual(patch);
  image.origin = patch.tl();
  Trace t;
  ASSERT_TRUE(detail::fit_saturated(f.planes, image, summary, c.pixels, &t));
  EXPECT_NEAR(t.u, u, 1e-4);
  EXPECT_NEAR(t.v, v, 1e-4);
  EXPECT_NEAR(t.m_uu, m_uu, 1e-3);
  EXPECT_NEAR(t.m_vv, m_vv, 1e-3);
  EXPECT_NEAR(t.m_uv, m_uv, 1e-3);
  EXPECT_NEAR(t.flux / (2 * kPi * amplitude * std::sqrt(det)), 1.0, 0.01);
  EXPECT_EQ(t.method, CentroidMethod::kGaussianFit);
}

}  // namespace
}  // namespace facetlab::vision
