// The photo classes lab photos fall into, beyond the default soft render: sharp focus
// (pixel-area integration only), exposures that saturate most traces, 8-bit output.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "render/energy_buffer.h"
#include "render/photo_renderer.h"
#include "render/sensor_model.h"

namespace facetlab::render {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// A distortion-free camera at (0, 0, -20) looking up (+z) at the plane screen z = 120: the
// screen -> image map is affine (u = 99.5 + x f / 140), so a polygon of uniform irradiance
// on the screen is a polygon of uniform irradiance in the image.
rig::Rig pinhole_rig() {
  rig::Rig rig;
  rig.camera.width_px = 200;
  rig.camera.height_px = 200;
  rig.camera.k_matrix << 1000, 0, 99.5, 0, 1000, 99.5, 0, 0, 1;
  rig.camera.rig_from_camera_rotation = Eigen::Matrix3d::Identity();
  rig.camera.rig_from_camera_translation_mm = Vector3d(0, 0, -20);
  rig.screen.kind = forward::Screen::Kind::kPlane;
  rig.screen.point_in_rig = Vector3d(0, 0, 120);
  rig.screen.normal_in_rig = Vector3d(0, 0, -1);
  return rig;
}
constexpr double kPxPerMm = 1000.0 / 140.0;

Vector2d image_of(const Vector3d& screen_point) {
  return Vector2d(99.5 + kPxPerMm * screen_point.x(), 99.5 + kPxPerMm * screen_point.y());
}

// An exit beam whose screen trace is `polygon` (convex, on z = 120).
forward::ExitBeam polygon_beam(const std::vector<Vector3d>& polygon, double flux_w) {
  forward::ExitBeam beam;
  beam.flux_w = flux_w;
  beam.stokes_w = Eigen::Vector4d(flux_w, 0, 0, 0);
  beam.path = {0};
  beam.events = "R";
  forward::ScreenTrace screen;
  screen.polygon_in_rig = polygon;
  beam.screen = screen;
  return beam;
}

// A pentagon with no side along a pixel axis, its image ~12 px across.
std::vector<Vector3d> slanted_pentagon(const Vector3d& centre) {
  std::vector<Vector3d> polygon;
  for (int k = 0; k < 5; ++k) {
    const double angle = 0.3 + 2.0 * 3.14159265358979 * k / 5;
    polygon.push_back(centre + 0.85 * Vector3d(std::cos(angle), 1.2 * std::sin(angle), 0));
  }
  return polygon;
}

bool inside_convex(const std::vector<Vector2d>& polygon, const Vector2d& p) {
  bool positive = false, negative = false;
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Vector2d a = polygon[k], b = polygon[(k + 1) % polygon.size()];
    const double cross = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
    positive = positive || cross > 0;
    negative = negative || cross < 0;
  }
  return !(positive && negative);
}

TEST(SharpFocus, EachPixelHoldsTheLightOfThePolygonAreaItCovers) {
  // Blur 0: a pixel's value is the irradiance integrated over its square. Brute force:
  // the fraction of a 100 x 100 midpoint grid of the pixel inside the polygon (error
  // <= one grid row along the edge crossing it: ~1.5 / 100 of a pixel's area).
  const rig::Rig rig = pinhole_rig();
  const Vector3d centre(0.313, -0.271, 120);
  const std::vector<Vector3d> polygon = slanted_pentagon(centre);
  std::vector<Vector2d> image_polygon;
  double twice_area_px = 0;
  Vector2d moment = Vector2d::Zero();
  for (const Vector3d& p : polygon) image_polygon.push_back(image_of(p));
  for (size_t k = 0; k < image_polygon.size(); ++k) {
    const Vector2d a = image_polygon[k], b = image_polygon[(k + 1) % image_polygon.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    twice_area_px += cross;
    moment += cross * (a + b);
  }
  const double area_px = 0.5 * std::abs(twice_area_px);
  const Vector2d centroid = moment / (3.0 * twice_area_px);
  forward::TraceResult result;
  const double flux_w = 1e-6;
  result.exit_beams.push_back(polygon_beam(polygon, flux_w));
  RenderOptions options;
  options.blur_sigma_px = 0;
  const RenderedLight light = render_light(rig, result, options);
  const double irradiance_w_per_px2 = flux_w / area_px;
  int full = 0, partial = 0;
  double worst = 0;
  for (int v = 0; v < 200; ++v) {
    for (int u = 0; u < 200; ++u) {
      int hits = 0;
      for (int i = 0; i < 100; ++i) {
        for (int j = 0; j < 100; ++j) {
          hits += inside_convex(image_polygon,
                                Vector2d(u - 0.5 + (i + 0.5) / 100, v - 0.5 + (j + 0.5) / 100))
                      ? 1
                      : 0;
        }
      }
      const double value = light.flux_w.at<double>(v, u) / irradiance_w_per_px2;
      worst = std::max(worst, std::abs(value - hits / 1e4));
      if (hits == 10000) {
        ++full;
        EXPECT_NEAR(value, 1.0, 1e-9) << u << " " << v;  // wholly inside: the irradiance
      } else if (hits > 0) {
        ++partial;
      } else {
        EXPECT_EQ(value, 0.0) << u << " " << v;  // sharp: no light off the polygon
      }
    }
  }
  EXPECT_LT(worst, 0.02);
  // The polygon's area lies between its full pixels and its full + edge pixels.
  EXPECT_LE(full, area_px);
  EXPECT_GE(full + partial, area_px);
  EXPECT_NEAR(light.traces[0].image_w / flux_w, 1.0, 1e-9);
  // The truth is the light's own centroid (the polygon's, the map being affine), not the
  // pixels' (which the grid moves: pixel locking).
  ASSERT_TRUE(light.traces[0].pixel);
  EXPECT_LT((*light.traces[0].pixel - centroid).norm(), 1e-6);
}

TEST(SharpFocus, DiscreteGaussianHasTheAskedVarianceAndSumsToOne) {
  // T(n; t) = exp(-t) I_n(t) has variance exactly t = sigma^2 (its generating function is
  // exp(t (z + 1/z - 2)) / ...; Lindeberg 1990), unlike a sampled Gaussian at small sigma.
  EXPECT_EQ(discrete_gaussian_kernel(0.0), std::vector<double>{1.0});
  for (double sigma : {0.2, 0.5, 0.9}) {
    const std::vector<double> kernel = discrete_gaussian_kernel(sigma);
    const int radius = static_cast<int>(kernel.size() / 2);
    double sum = 0, variance = 0;
    for (int i = -radius; i <= radius; ++i) {
      sum += kernel[i + radius];
      variance += i * i * kernel[i + radius];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_NEAR(variance, sigma * sigma, 1e-9) << sigma;
  }
}

TEST(SharpFocus, SmallBlurSpreadsTheSharpImageByItsVariance) {
  // Blur 0.5 px on top of the pixel-area integration: the image's second moment about the
  // truth grows by sigma^2 per axis over the sharp render's (a convolution adds variances).
  const rig::Rig rig = pinhole_rig();
  forward::TraceResult result;
  result.exit_beams.push_back(polygon_beam(slanted_pentagon(Vector3d(0.1, 0.2, 120)), 1e-6));
  auto second_moment_u = [&](double blur) {
    RenderOptions options;
    options.blur_sigma_px = blur;
    const RenderedLight light = render_light(rig, result, options);
    double sum = 0, su = 0, suu = 0;
    for (int v = 0; v < 200; ++v) {
      for (int u = 0; u < 200; ++u) {
        const double e = light.flux_w.at<double>(v, u);
        sum += e;
        su += e * u;
        suu += e * u * u;
      }
    }
    return suu / sum - (su / sum) * (su / sum);
  };
  EXPECT_NEAR(second_moment_u(0.5) - second_moment_u(0.0), 0.25, 1e-9);
}

TEST(Exposure, SaturateFractionClipsThatShareOfTheTraces) {
  // Ten traces whose fluxes span 10^3; exposed for 0.7 of them to clip, the noiseless
  // photo's brightest pixel of exactly 7 traces is at the top code.
  const rig::Rig rig = pinhole_rig();
  forward::TraceResult result;
  for (int k = 0; k < 10; ++k) {
    const Vector3d centre(-10.0 + 2.2 * k, 0.5 * k - 2.0, 120);
    result.exit_beams.push_back(polygon_beam(slanted_pentagon(centre), 1e-6 * std::pow(2.0, k)));
  }
  RenderOptions options;
  options.blur_sigma_px = 1.0;
  RenderedLight light = render_light(rig, result, options);
  SensorSettings sensor;
  sensor.noise = false;
  sensor.bits = 8;
  sensor.exposure_s = exposure_for_saturated_fraction(light, sensor, 0.7);
  const std::vector<RenderedTrace> traces = light.traces;
  const Photo photo = photograph(std::move(light), options, sensor, 1);
  int clipped = 0;
  for (const RenderedTrace& trace : traces) {
    const cv::Point pixel(static_cast<int>(std::lround(trace.pixel->x())),
                          static_cast<int>(std::lround(trace.pixel->y())));
    double peak = 0;
    cv::minMaxLoc(photo.image(cv::Rect(pixel - cv::Point(7, 7), cv::Size(15, 15))), nullptr, &peak);
    clipped += peak == 255.0 ? 1 : 0;
  }
  EXPECT_EQ(clipped, 7);
}

TEST(EightBit, CodesAreWholeNumbersClippedAtTheTopWithRoundingVariance) {
  // 8 bit, 0.5 DN per e-, mean 40 e- + read noise 2 e-: DN mean = black + 20 and variance
  // (40 + 4) 0.25 + 1/12 (the rounding of a signal spread over many codes; Sheppard). Over
  // 250000 pixels the sampling errors are 0.005 DN and 0.03 DN^2; allow 5x. A mean far
  // above the well reads 255 everywhere.
  SensorSettings sensor;
  sensor.bits = 8;
  sensor.black_level_dn = 10;
  sensor.dn_per_e = 0.5;
  sensor.read_noise_e = 2.0;
  sensor.full_well_e = 400;
  std::mt19937_64 rng(3);
  const cv::Mat image =
      electrons_to_image(cv::Mat(500, 500, CV_64F, cv::Scalar(40.0)), sensor, rng);
  ASSERT_EQ(image.type(), CV_8U);
  cv::Mat as_double;
  image.convertTo(as_double, CV_64F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(as_double, mean, stddev);
  EXPECT_NEAR(mean[0], 30.0, 0.03);
  EXPECT_NEAR(stddev[0] * stddev[0], 44 * 0.25 + 1.0 / 12.0, 0.15);
  sensor.full_well_e = 1e5;
  const cv::Mat bright =
      electrons_to_image(cv::Mat(20, 20, CV_64F, cv::Scalar(2000.0)), sensor, rng);
  double lo = 0;
  cv::minMaxLoc(bright, &lo, nullptr);
  EXPECT_EQ(lo, 255.0);
}

}  // namespace
}  // namespace facetlab::render
