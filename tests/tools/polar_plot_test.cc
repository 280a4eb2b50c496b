#include "tools/polar_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/tools/scratch_dir.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::cli {
namespace {

namespace fs = std::filesystem;
using forward::ExitBeam;
using forward::Screen;
using forward::TraceResult;

class PolarPlot : public facetlab::test::ScratchDirTest {
 protected:
  PolarPlot() : ScratchDirTest("facetlab_polar_") {}

  cv::Mat polar(const TraceResult& result) {
    const std::string path = (dir_ / "polar.png").string();
    write_polar_plot_png(result, path);
    return cv::imread(path, cv::IMREAD_GRAYSCALE);
  }
  cv::Mat screen_plot(const TraceResult& result, const Screen& screen) {
    const std::string path = (dir_ / "screen.png").string();
    write_screen_plot_png(result, screen, path);
    return cv::imread(path, cv::IMREAD_GRAYSCALE);
  }
};

ExitBeam beam(const Eigen::Vector3d& direction, double flux_w, double area_mm2) {
  ExitBeam b;
  b.direction_in_rig = direction.normalized();
  b.flux_w = flux_w;
  b.stokes_w = Eigen::Vector4d(flux_w, 0, 0, 0);
  b.area_mm2 = area_mm2;
  return b;
}

TraceResult result_with(const std::vector<ExitBeam>& beams) {
  TraceResult result;
  result.exit_beams = beams;
  result.energy.input_w = 1.0;
  for (const auto& b : beams) result.energy.exited_w += b.flux_w;
  result.energy.untraced_w = 1.0 - result.energy.exited_w;
  return result;
}

// The projection written out again from its definition (thesis Fig. 4.4: radius = angle from
// the pole, angle = azimuth; 90 deg at the rim; +x right, +y up in image terms).
Eigen::Vector2d expected_pixel(const PolarPlotLayout& layout, double from_pole_deg,
                               double azimuth_deg, bool upper) {
  const Eigen::Vector2d center = upper ? layout.upper_center_px : layout.lower_center_px;
  const double r = layout.disc_radius_px * from_pole_deg / 90.0;
  return center +
         r * Eigen::Vector2d(std::cos(azimuth_deg * kPi / 180), -std::sin(azimuth_deg * kPi / 180));
}

Eigen::Vector3d direction_at(double from_pole_deg, double azimuth_deg, bool upper) {
  const double t = from_pole_deg * kPi / 180;
  const double a = azimuth_deg * kPi / 180;
  return {std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), (upper ? 1 : -1) * std::cos(t)};
}

// Mean grey of the 5 x 5 pixels around `at`.
double patch_mean(const cv::Mat& grey, const Eigen::Vector2d& at) {
  const int u = static_cast<int>(std::lround(at.x()));
  const int v = static_cast<int>(std::lround(at.y()));
  return cv::mean(grey(cv::Rect(u - 2, v - 2, 5, 5)))[0];
}

TEST_F(PolarPlot, DecodesWithTheLayoutSize) {
  const PolarPlotLayout layout;
  for (const TraceResult& result : {TraceResult{}, result_with({beam({0, 0, 1}, 0.5, 1.0)})}) {
    const cv::Mat image = polar(result);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.cols, layout.width_px);
    EXPECT_EQ(image.rows, layout.height_px);
    EXPECT_EQ(image.cols, 1200);
    EXPECT_EQ(image.rows, 650);
  }
  EXPECT_THROW(write_polar_plot_png(TraceResult{}, (dir_ / "no_such_dir" / "p.png").string()),
               InputError);
}

TEST_F(PolarPlot, ProjectionIsEquidistantAzimuthal) {
  const PolarPlotLayout layout;
  for (const bool upper : {true, false}) {
    for (const double from_pole : {0.0, 15.0, 45.0, 60.0, 89.0}) {
      for (const double azimuth : {0.0, 30.0, 90.0, 200.0, 315.0}) {
        const Eigen::Vector2d got =
            polar_plot_pixel(layout, direction_at(from_pole, azimuth, upper));
        EXPECT_NEAR((got - expected_pixel(layout, from_pole, azimuth, upper)).norm(), 0.0, 1e-9)
            << from_pole << " " << azimuth << " " << upper;
      }
    }
  }
  // The horizon z = 0 belongs to the upper disc's rim.
  EXPECT_NEAR((polar_plot_pixel(layout, {1, 0, 0}) - expected_pixel(layout, 90, 0, true)).norm(),
              0.0, 1e-9);
}

TEST_F(PolarPlot, PoleBeamDarkensTheUpperCentreOnly) {
  const PolarPlotLayout layout;
  const cv::Mat empty = polar(TraceResult{});
  const cv::Mat lit = polar(result_with({beam({0, 0, 1}, 1e-3, 1.0)}));
  // Grid spokes cross at the centre, but light grey on white.
  EXPECT_GT(patch_mean(empty, layout.upper_center_px), 200.0);
  // The only beam is the brightest: black (grey 0) on a spot of 14 px radius.
  EXPECT_LT(patch_mean(lit, layout.upper_center_px), 10.0);
  EXPECT_GT(patch_mean(lit, layout.lower_center_px), 200.0);
}

TEST_F(PolarPlot, BeamLandsWhereTheProjectionSays) {
  const PolarPlotLayout layout;
  // Azimuth 90 deg, 45 deg from the pole: straight up from the centre, half the radius.
  const cv::Mat upper = polar(result_with({beam(direction_at(45, 90, true), 1e-3, 1.0)}));
  const Eigen::Vector2d at = expected_pixel(layout, 45, 90, true);
  EXPECT_NEAR(at.x(), layout.upper_center_px.x(), 1e-9);
  EXPECT_NEAR(at.y(), layout.upper_center_px.y() - layout.disc_radius_px / 2, 1e-9);
  EXPECT_LT(patch_mean(upper, at), 10.0);
  // Not mirrored, not rotated, not in the other disc.
  EXPECT_GT(patch_mean(upper, expected_pixel(layout, 45, 270, true)), 200.0);
  EXPECT_GT(patch_mean(upper, expected_pixel(layout, 45, 0, true)), 200.0);
  EXPECT_GT(patch_mean(upper, expected_pixel(layout, 45, 90, false)), 200.0);

  const cv::Mat lower = polar(result_with({beam(direction_at(45, 90, false), 1e-3, 1.0)}));
  EXPECT_LT(patch_mean(lower, expected_pixel(layout, 45, 90, false)), 10.0);
  EXPECT_GT(patch_mean(lower, expected_pixel(layout, 45, 90, true)), 200.0);
}

TEST_F(PolarPlot, DarknessFollowsLogFluxAndSizeFollowsArea) {
  const PolarPlotLayout layout;
  // Flux 1 W and 1e-3 W: the weaker is 3 of the 6 decades down, half-way on the grey scale
  // from black (0) to the faintest shade (225): 112.5.
  const cv::Mat shades = polar(result_with(
      {beam(direction_at(30, 0, true), 1.0, 1.0), beam(direction_at(30, 180, true), 1e-3, 1.0)}));
  EXPECT_LT(patch_mean(shades, expected_pixel(layout, 30, 0, true)), 10.0);
  EXPECT_NEAR(patch_mean(shades, expected_pixel(layout, 30, 180, true)), 112.5, 3.0);

  // Cross-sections 1 mm^2 and 0.25 mm^2 of equal flux: spot areas 4 : 1.
  const cv::Mat sizes = polar(result_with(
      {beam(direction_at(30, 0, true), 1.0, 1.0), beam(direction_at(30, 180, true), 1.0, 0.25)}));
  auto dark_pixels = [&](const Eigen::Vector2d& at) {
    const cv::Rect window(static_cast<int>(at.x()) - 25, static_cast<int>(at.y()) - 25, 51, 51);
    cv::Mat dark;
    cv::threshold(sizes(window), dark, 100, 255, cv::THRESH_BINARY_INV);
    return static_cast<double>(cv::countNonZero(dark));
  };
  const double big = dark_pixels(expected_pixel(layout, 30, 0, true));
  const double small = dark_pixels(expected_pixel(layout, 30, 180, true));
  EXPECT_NEAR(big, kPi * 14 * 14, 0.1 * kPi * 14 * 14);  // the largest spot: 14 px radius
  EXPECT_NEAR(big / small, 4.0, 0.6);
}

TEST_F(PolarPlot, ScreenPlotsDrawTheTraces) {
  const PolarPlotLayout layout;
  ExitBeam up = beam({0, 0, 1}, 1e-3, 1.0);
  forward::ScreenTrace trace;
  trace.polygon_in_rig = {{10, 10, 100}, {30, 10, 100}, {30, 25, 100}, {10, 25, 100}};
  trace.centroid_in_rig = Eigen::Vector3d(20, 17.5, 100);
  trace.area_mm2 = 300;
  trace.irradiance_w_per_mm2 = 1e-3 / 300;
  up.screen = trace;

  Screen plane;
  plane.kind = Screen::Kind::kPlane;
  plane.point_in_rig = Eigen::Vector3d(0, 0, 100);
  plane.normal_in_rig = Eigen::Vector3d(0, 0, -1);
  plane.hole_radius_mm = 2;
  auto count_black = [](const cv::Mat& grey) {
    cv::Mat dark;
    cv::threshold(grey(cv::Rect(80, 80, 880, 520)), dark, 20, 255, cv::THRESH_BINARY_INV);
    return cv::countNonZero(dark);
  };
  const cv::Mat with_trace = screen_plot(result_with({up}), plane);
  ASSERT_EQ(with_trace.cols, 1200);
  ASSERT_EQ(with_trace.rows, 650);
  const cv::Mat without_trace = screen_plot(result_with({beam({0, 0, 1}, 1e-3, 1.0)}), plane);
  // The 20 x 15 mm trace spans most of the plot box (it is fitted to the traces): far more
  // than a thousand black pixels, where the empty plot has only text and no black area.
  EXPECT_GT(count_black(with_trace), 20000);
  EXPECT_LT(count_black(without_trace), 2000);

  // A sphere screen centred at the stone: the trace straight above its centre lands at the
  // centre of the upper disc.
  Screen sphere;
  sphere.kind = Screen::Kind::kSphere;
  sphere.radius_mm = 100;
  trace.polygon_in_rig = {{-5, -5, 99.7}, {5, -5, 99.7}, {5, 5, 99.7}, {-5, 5, 99.7}};
  trace.centroid_in_rig = Eigen::Vector3d(0, 0, 99.7);
  up.screen = trace;
  const cv::Mat on_sphere = screen_plot(result_with({up}), sphere);
  EXPECT_LT(patch_mean(on_sphere, layout.upper_center_px), 10.0);
  EXPECT_GT(patch_mean(on_sphere, layout.lower_center_px), 200.0);

  Screen far;
  const cv::Mat far_plot = screen_plot(result_with({up}), far);
  EXPECT_EQ(far_plot.cols, 1200);
}

}  // namespace
}  // namespace facetlab::cli
