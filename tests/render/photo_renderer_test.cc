#include "render/photo_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include "forward/cuts.h"
#include "forward/tracer.h"
#include "render/render_truth.h"
#include "render/sensor_model.h"
#include "rig/rig_json.h"
#include "tests/render/lab_rig.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::render {

using rig::pixel_from_screen_point;
using rig::pixel_in_image;
using rig::Rig;
using rig::scene_for_rig;
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// A distortion-free camera at (0, 0, -20) looking straight up (+z) at the plane screen
// z = 120: a screen point (x, y) images at u = cx + f x / 140, v = cy + f y / 140, an
// affine map, so uniform light on the screen is uniform in the image.
Rig pinhole_rig(double hole_radius_mm) {
  Rig rig;
  rig.camera.width_px = 200;
  rig.camera.height_px = 200;
  rig.camera.k_matrix << 1000, 0, 99.5, 0, 1000, 99.5, 0, 0, 1;
  rig.camera.rig_from_camera_rotation = Eigen::Matrix3d::Identity();
  rig.camera.rig_from_camera_translation_mm = Vector3d(0, 0, -20);
  rig.screen.kind = forward::Screen::Kind::kPlane;
  rig.screen.point_in_rig = Vector3d(0, 0, 120);
  rig.screen.normal_in_rig = Vector3d(0, 0, -1);
  rig.screen.hole_radius_mm = hole_radius_mm;
  return rig;
}
constexpr double kPinholePxPerMm = 1000.0 / 140.0;

// One exit beam whose screen trace is the axis-aligned square of side `side_mm` centred at
// `centre` on the plane z = 120 (no cross-section: the renderer draws the screen polygon).
forward::TraceResult square_trace(const Vector3d& centre, double side_mm, double flux_w) {
  forward::ExitBeam beam;
  beam.flux_w = flux_w;
  beam.stokes_w = Eigen::Vector4d(flux_w, 0, 0, 0);
  beam.direction_in_rig = (centre - Vector3d::Zero()).normalized();
  beam.path = {0};
  beam.events = "R";
  forward::ScreenTrace screen;
  const double h = side_mm / 2;
  screen.polygon_in_rig = {centre + Vector3d(-h, -h, 0), centre + Vector3d(h, -h, 0),
                           centre + Vector3d(h, h, 0), centre + Vector3d(-h, h, 0)};
  screen.centroid_in_rig = centre;
  screen.area_mm2 = side_mm * side_mm;
  screen.irradiance_w_per_mm2 = flux_w / screen.area_mm2;
  beam.screen = screen;
  forward::TraceResult result;
  result.exit_beams.push_back(beam);
  result.facet_names = {"table"};
  result.energy.input_w = flux_w;
  result.energy.exited_w = flux_w;
  return result;
}

// Energy centroid of an image, summed here independently of the renderer.
Vector2d image_centroid(const cv::Mat& image_w, double* total = nullptr) {
  double sum = 0, su = 0, sv = 0;
  for (int v = 0; v < image_w.rows; ++v) {
    for (int u = 0; u < image_w.cols; ++u) {
      const double e = image_w.at<double>(v, u);
      sum += e;
      su += e * u;
      sv += e * v;
    }
  }
  if (total) *total = sum;
  return Vector2d(su / sum, sv / sum);
}

// Brute force: the mean pixel of a 400 x 400 midpoint grid over the square, each point
// mapped by the rig's own screen -> pixel map. Uniform irradiance on the screen gives equal
// weight to equal screen areas, so this is the energy centroid with no blur (a symmetric
// blur does not move it). Midpoint-rule error is O(h^2) of a smooth map: < 1e-6 px here.
Vector2d brute_force_centroid(const Rig& rig, const Vector3d& centre, double side_mm) {
  constexpr int kSteps = 400;
  Vector2d sum = Vector2d::Zero();
  for (int i = 0; i < kSteps; ++i) {
    for (int j = 0; j < kSteps; ++j) {
      const Vector3d p = centre + Vector3d(side_mm * ((i + 0.5) / kSteps - 0.5),
                                           side_mm * ((j + 0.5) / kSteps - 0.5), 0);
      sum += *pixel_from_screen_point(rig, p);
    }
  }
  return sum / (kSteps * kSteps);
}

TEST(PhotoRenderer, BlurredTraceCentroidMatchesTruthAndBruteForce) {
  const Rig rig = plane_rig();
  const Vector3d centre(12, 30, 120);
  for (double side_mm : {0.2, 2.0}) {
    const forward::TraceResult result = square_trace(centre, side_mm, 1e-4);
    RenderOptions options;
    options.blur_sigma_px = 1.5;
    const RenderedLight light = render_light(rig, result, options);
    ASSERT_EQ(light.traces.size(), 1u);
    const RenderedTrace& trace = light.traces[0];
    ASSERT_TRUE(trace.pixel);
    EXPECT_TRUE(trace.visible);
    // The truth file's number is the centroid of the deposited energy (contract: 0.01 px).
    RenderRecord record;
    record.rig = &rig;
    record.result = &result;
    record.light = &light;
    const nlohmann::json truth = render_truth_to_json(record);
    const Vector2d truth_pixel(truth["traces"][0]["pixel"][0].get<double>(),
                               truth["traces"][0]["pixel"][1].get<double>());
    const Vector2d measured = image_centroid(light.flux_w);
    EXPECT_LT((truth_pixel - measured).norm(), 0.01) << side_mm;
    EXPECT_LT((truth_pixel - measured).norm(), 1e-9) << side_mm;  // same sums, other order
    // Against the brute-force centroid: the renderer puts each cell (<= 1 px) at its
    // image centroid while the true density follows the perspective Jacobian, whose
    // relative change is ~3 (0.08 mm depth per px) / 175 mm = 1.4e-3 per px here; a cell's
    // centroid moves by < cell^2 x gradient / 18 = 1e-4 px, all in the same direction.
    const Vector2d brute = brute_force_centroid(rig, centre, side_mm);
    EXPECT_LT((truth_pixel - brute).norm(), 2e-3)
        << side_mm << " truth " << truth_pixel.transpose() << " brute " << brute.transpose()
        << " centre " << pixel_from_screen_point(rig, centre)->transpose();
  }
}

TEST(PhotoRenderer, NoiselessPhotoCentroidMatchesTruth) {
  const Rig rig = plane_rig();
  const forward::TraceResult result = square_trace(Vector3d(-20, 10, 120), 1.0, 1e-5);
  RenderOptions options;
  SensorSettings sensor;
  sensor.noise = false;
  sensor.bits = 16;
  sensor.black_level_dn = 100;
  const Photo photo = render_photo(rig, result, options, sensor, 7);
  cv::Mat signal;
  photo.image.convertTo(signal, CV_64F);
  signal -= sensor.black_level_dn;
  double peak = 0;
  cv::minMaxLoc(signal, nullptr, &peak);
  ASSERT_GT(peak, 1000.0);               // a well exposed spot ...
  ASSERT_LT(peak, 65535.0 - 100.0 - 1);  // ... that does not saturate
  // Rounding to whole DN moves each pixel by < 0.5 DN against a total of ~1e5 DN.
  EXPECT_LT((image_centroid(signal) - *photo.light.traces[0].pixel).norm(), 0.01);
}

TEST(PhotoRenderer, AutoExposurePutsThePeakAtTheAskedFractionOfTheWell) {
  // Exposure chosen for 0.5 of a 20000 e- well at 1 DN/e-, no noise, black 0: the
  // brightest pixel reads 10000 DN exactly (e = flux x exposure x gain by definition).
  const Rig rig = plane_rig();
  RenderOptions options;
  RenderedLight light = render_light(rig, square_trace(Vector3d(-20, 10, 120), 1.0, 1e-3), options);
  SensorSettings sensor;
  sensor.noise = false;
  sensor.black_level_dn = 0;
  sensor.dn_per_e = 1.0;
  sensor.exposure_s = exposure_for_peak(light, sensor, 0.5);
  const Photo photo = photograph(std::move(light), options, sensor, 1);
  double peak = 0;
  cv::minMaxLoc(photo.image, nullptr, &peak);
  EXPECT_EQ(peak, 10000.0);
}

TEST(PhotoRenderer, EnergyIsConservedInsideTheImage) {
  const Rig rig = plane_rig();
  const double flux_w = 3e-5;
  for (double blur : {0.0, 1.5, 6.0}) {
    RenderOptions options;
    options.blur_sigma_px = blur;
    const RenderedLight light =
        render_light(rig, square_trace(Vector3d(5, 40, 120), 3.0, flux_w), options);
    double total = 0;
    image_centroid(light.flux_w, &total);
    EXPECT_NEAR(total / flux_w, 1.0, 1e-9) << blur;
    EXPECT_NEAR(light.traces[0].image_w / flux_w, 1.0, 1e-9);
    EXPECT_LT(std::abs(light.traces[0].outside_w), 1e-12 * flux_w);
    EXPECT_EQ(light.traces[0].hole_w, 0.0);
  }
}

TEST(PhotoRenderer, CrossSectionCarriedAlongTheBeamMatchesItsScreenPolygon) {
  // A beam leaving obliquely: its square cross-section, carried along the direction onto
  // the plane, becomes a parallelogram; drawing either gives the same light (a parallel
  // projection onto a plane maps uniform irradiance to uniform irradiance).
  const Rig rig = plane_rig();
  const Vector3d direction = Vector3d(0.3, 0.2, 1).normalized();
  const Vector3d e1 = direction.unitOrthogonal();
  const Vector3d e2 = direction.cross(e1);
  const Vector3d start(1, 2, 3);
  forward::TraceResult result = square_trace(Vector3d(0, 0, 120), 1.0, 1e-4);
  forward::ExitBeam& beam = result.exit_beams[0];
  beam.direction_in_rig = direction;
  beam.cross_section_in_rig = {start - e1 - e2, start + e1 - e2, start + e1 + e2, start - e1 + e2};
  beam.screen->polygon_in_rig.clear();
  for (const Vector3d& p : beam.cross_section_in_rig) {
    const double s = (120 - p.z()) / direction.z();
    beam.screen->polygon_in_rig.push_back(p + s * direction);
  }
  const RenderedLight carried = render_light(rig, result, {});
  beam.cross_section_in_rig.clear();
  const RenderedLight on_screen = render_light(rig, result, {});
  EXPECT_NEAR(carried.traces[0].image_w / 1e-4, 1.0, 1e-9);
  EXPECT_NEAR(on_screen.traces[0].image_w / 1e-4, 1.0, 1e-9);
  // Both are within 3e-4 px of the true centroid (see the brute-force test).
  EXPECT_LT((*carried.traces[0].pixel - *on_screen.traces[0].pixel).norm(), 1e-3);
}

TEST(PhotoRenderer, LightPastTheImageBorderIsReportedOutside) {
  // The square x in [13, 15] mm images to u in [192.36, 206.64], symmetric about the
  // image edge u = 199.5, with uniform density (affine map). A cell's energy at u goes to
  // the image in the share f(u) = clamp(200 - u, 0, 1) (bilinear weights of pixels 199
  // and 200), whose integral over a profile symmetric about 199.5 is exactly half. Cells
  // stand in for the uniform density with point masses: exact for a linear f, off by at
  // most h/8 per unit energy for the cells (width h) across one of f's two kinks; these
  // carry 2h / 14.3 px of the energy, so with h = 0.25 px the error is < 0.0044.
  const Rig rig = pinhole_rig(0.0);
  ASSERT_NEAR(99.5 + kPinholePxPerMm * 14.0, 199.5, 1e-12);
  for (double blur : {0.0, 2.0}) {
    RenderOptions options;
    options.blur_sigma_px = blur;
    options.max_cell_px = 0.25;
    const RenderedLight light =
        render_light(rig, square_trace(Vector3d(14, 0, 120), 2.0, 1e-4), options);
    const RenderedTrace& trace = light.traces[0];
    EXPECT_NEAR(trace.image_w / 1e-4, 0.5, 0.0044) << blur;
    EXPECT_NEAR((trace.image_w + trace.outside_w) / 1e-4, 1.0, 1e-12) << blur;
    double total = 0;
    image_centroid(light.flux_w, &total);
    EXPECT_NEAR(total, trace.image_w, 1e-15);
    EXPECT_EQ(light.totals.outside_w, trace.outside_w);
  }
  // Entirely outside: nothing in the image, no centroid, not visible.
  const RenderedLight gone = render_light(rig, square_trace(Vector3d(40, 0, 120), 2.0, 1e-4), {});
  EXPECT_FALSE(gone.traces[0].pixel);
  EXPECT_FALSE(gone.traces[0].visible);
  EXPECT_NEAR(gone.traces[0].outside_w, 1e-4, 1e-18);
}

TEST(PhotoRenderer, HugeTraceKeepsTheLightInTheImageAndCullsTheRest) {
  // A 400 mm square over the pinhole rig's screen: the image sees x, y in [-14, 14] mm
  // (u = 99.5 + 7.14 x spans [-0.5, 199.5]), so 28^2 / 400^2 of the flux reaches it (an
  // affine map: uniform density). The point-mass cells err only across f's kinks along the
  // four image sides (see the border test): <= 1/8 of the energy of the 1 px wide rim
  // cells, 4 / 200 of the image's, i.e. 0.25% of it. Cells far outside are culled
  // (otherwise 2857^2 px of cells).
  const Rig rig = pinhole_rig(0.0);
  const double flux_w = 1e-3;
  const RenderedLight light =
      render_light(rig, square_trace(Vector3d(0, 0, 120), 400.0, flux_w), {});
  const double expected = flux_w * 28.0 * 28.0 / (400.0 * 400.0);
  EXPECT_NEAR(light.traces[0].image_w / expected, 1.0, 0.0025);
  EXPECT_NEAR((light.traces[0].image_w + light.traces[0].outside_w) / flux_w, 1.0, 1e-12);
  // Uniform inside: a pixel away from the border holds 1 / 200^2 of the image's light, up
  // to the ripple of the cells' point masses (a regular lattice of <= 1 px under a 1.5 px
  // blur leaves e^(-2 pi^2 1.5^2) = e^-44; where leaf grids of different cell sizes meet
  // it is larger, measured 0.1%): allow 1%.
  EXPECT_NEAR(light.flux_w.at<double>(50, 120) / (expected / 40000.0), 1.0, 0.01);
}

TEST(PhotoRenderer, LightInTheHoleIsLostAndTheHoleIsDark) {
  // A 10 mm square over the 2 mm hole: the hole takes pi r^2 / 100 of the flux. Cells of
  // 0.5 px decide by their centroid, so the rim (90 px long) is resolved to ~0.25 px^2
  // per cell: a relative error of ~sqrt(180) x 0.1 / 640 px^2 = 0.2%.
  const Rig rig = pinhole_rig(2.0);
  RenderOptions options;
  options.max_cell_px = 0.5;
  options.blur_sigma_px = 0.0;
  options.ambient_e_per_px = 50;
  const RenderedLight light =
      render_light(rig, square_trace(Vector3d(0, 0, 120), 10.0, 1e-4), options);
  const RenderedTrace& trace = light.traces[0];
  EXPECT_NEAR(trace.hole_w / (1e-4 * kPi * 4.0 / 100.0), 1.0, 0.01);
  EXPECT_NEAR((trace.image_w + trace.hole_w) / 1e-4, 1.0, 1e-9);
  // The centroid is the hole's centre, which is not on the screen: not visible.
  EXPECT_LT((*trace.pixel - Vector2d(99.5, 99.5)).norm(), 0.05);
  EXPECT_FALSE(trace.visible);
  // No light and no ambient light at the hole's centre; both just outside its rim
  // (2 mm = 14.3 px).
  EXPECT_EQ(light.flux_w.at<double>(100, 100), 0.0);
  EXPECT_EQ(light.screen_mask.at<std::uint8_t>(100, 100), 0);
  EXPECT_GT(light.flux_w.at<double>(100, 116), 0.0);
  EXPECT_EQ(light.screen_mask.at<std::uint8_t>(100, 116), 1);
  EXPECT_EQ(light.screen_mask.at<std::uint8_t>(0, 0), 1);
}

TEST(PhotoRenderer, MaskedPixelsAreDarkAndCounted) {
  // Masking the pixels u <= 99 takes half of a square imaged symmetrically about 99.5, to
  // the same 0.0044 as the image border (same argument, with pixels 99 and 100).
  const Rig rig = pinhole_rig(0.0);
  RenderOptions options;
  options.blur_sigma_px = 0;
  options.max_cell_px = 0.25;
  options.mask = cv::Mat(200, 200, CV_8U, cv::Scalar(1));
  options.mask.colRange(0, 100).setTo(0);
  const RenderedLight light =
      render_light(rig, square_trace(Vector3d(0, 0, 120), 2.0, 1e-4), options);
  EXPECT_NEAR(light.traces[0].masked_w / 1e-4, 0.5, 0.0044);
  EXPECT_NEAR((light.traces[0].image_w + light.traces[0].masked_w) / 1e-4, 1.0, 1e-12);
  EXPECT_EQ(light.flux_w.at<double>(100, 95), 0.0);
  EXPECT_GT(light.flux_w.at<double>(100, 104), 0.0);
}

TEST(SensorModel, FlatExposureHasPoissonPlusReadNoiseStatistics) {
  // Mean mu = 400 e-, read noise 5 e-, 1 DN per e-: mean DN = black + 400, variance
  // mu + 5^2 + 1/12 (rounding). Over N = 250000 pixels the sampling errors are
  // sqrt(425 / N) = 0.04 DN (mean) and 425 sqrt(2 / N) = 1.2 DN^2 (variance); allow 5x.
  SensorSettings sensor;
  sensor.bits = 16;
  sensor.black_level_dn = 100;
  sensor.dn_per_e = 1.0;
  sensor.read_noise_e = 5.0;
  sensor.full_well_e = 1e5;
  std::mt19937_64 rng(42);
  const cv::Mat image =
      electrons_to_image(cv::Mat(500, 500, CV_64F, cv::Scalar(400.0)), sensor, rng);
  cv::Mat as_double;
  image.convertTo(as_double, CV_64F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(as_double, mean, stddev);
  EXPECT_NEAR(mean[0], 500.0, 0.2);
  EXPECT_NEAR(stddev[0] * stddev[0], 400.0 + 25.0 + 1.0 / 12.0, 6.0);
  // Without noise the same exposure is exactly 500 everywhere.
  sensor.noise = false;
  const cv::Mat quiet = electrons_to_image(cv::Mat(50, 50, CV_64F, cv::Scalar(400.0)), sensor, rng);
  double lo = 0, hi = 0;
  cv::minMaxLoc(quiet, &lo, &hi);
  EXPECT_EQ(lo, 500.0);
  EXPECT_EQ(hi, 500.0);
}

TEST(SensorModel, SaturationClipsAtTheFullWell) {
  SensorSettings sensor;
  sensor.bits = 16;
  sensor.black_level_dn = 100;
  sensor.dn_per_e = 1.0;
  sensor.full_well_e = 20000;
  sensor.read_noise_e = 0.0;
  std::mt19937_64 rng(1);
  // 1e6 e- and 1e15 e- (far past any int) both fill the well: black + 20000 DN exactly.
  for (double mean_e : {1e6, 1e15}) {
    const cv::Mat image =
        electrons_to_image(cv::Mat(20, 20, CV_64F, cv::Scalar(mean_e)), sensor, rng);
    double lo = 0, hi = 0;
    cv::minMaxLoc(image, &lo, &hi);
    EXPECT_EQ(lo, 20100.0) << mean_e;
    EXPECT_EQ(hi, 20100.0) << mean_e;
  }
  // The automatic conversion gain maps the full well to the top DN, 255 for 8 bits.
  sensor.bits = 8;
  sensor.black_level_dn = 4;
  sensor.dn_per_e = 0;
  const cv::Mat image = electrons_to_image(cv::Mat(5, 5, CV_64F, cv::Scalar(5e4)), sensor, rng);
  EXPECT_EQ(image.type(), CV_8U);
  EXPECT_EQ(image.at<std::uint8_t>(2, 2), 255);
  EXPECT_DOUBLE_EQ(effective_dn_per_e(sensor), 251.0 / 20000.0);
}

TEST(SensorModel, GammaEncodesAboveBlack) {
  // Half the range above black with gamma 2.2 reads black + span x 0.5^(1/2.2).
  SensorSettings sensor;
  sensor.noise = false;
  sensor.bits = 16;
  sensor.black_level_dn = 0;
  sensor.gamma = 2.2;
  sensor.full_well_e = 65535;
  std::mt19937_64 rng(1);
  const cv::Mat image =
      electrons_to_image(cv::Mat(1, 1, CV_64F, cv::Scalar(65535 / 2.0)), sensor, rng);
  EXPECT_EQ(image.at<std::uint16_t>(0, 0), std::round(65535 * std::pow(0.5, 1 / 2.2)));
}

TEST(SensorModel, SpeckleIsExponentialWithMeanOne) {
  // Fully developed speckle: intensity exponential, mean 1 and variance 1. With grain
  // 2 px there are ~1e6 / (4 pi 2^2) = 2e4 independent grains: the variance's sampling
  // error is sqrt(8 / 2e4) = 0.02; allow 0.1.
  std::mt19937_64 rng(5);
  const cv::Mat speckle = speckle_pattern(cv::Size(1000, 1000), 2.0, rng);
  cv::Scalar mean, stddev;
  cv::meanStdDev(speckle, mean, stddev);
  EXPECT_NEAR(mean[0], 1.0, 1e-12);  // scaled to mean 1
  EXPECT_NEAR(stddev[0] * stddev[0], 1.0, 0.1);
  // P(I > 3) = e^-3 for an exponential law.
  const double above = cv::countNonZero(speckle > 3.0) / 1e6;
  EXPECT_NEAR(above, std::exp(-3.0), 0.01);
}

TEST(SensorModel, BadSettingsAreInputErrors) {
  SensorSettings sensor;
  sensor.bits = 12;
  EXPECT_THROW(validate_sensor(sensor), InputError);
  sensor.bits = 8;
  sensor.exposure_s = -1;
  EXPECT_THROW(validate_sensor(sensor), InputError);
  RenderOptions options;
  options.blur_sigma_px = std::nan("");
  EXPECT_THROW(validate_render_options(options, plane_rig().camera), InputError);
  options.blur_sigma_px = 1;
  options.mask = cv::Mat(10, 10, CV_8U);
  EXPECT_THROW(validate_render_options(options, plane_rig().camera), InputError);
}

// Release only: three full renders, 22 s under the sanitizers, whose pass the other
// renderer tests cover on the same code.
TEST(PhotoRendererReleaseOnly, SameSeedSameBytesOtherSeedOtherNoise) {
  const Rig rig = plane_rig();
  const forward::TraceResult result = square_trace(Vector3d(-20, 10, 120), 2.0, 1e-4);
  RenderOptions options;
  options.ambient_e_per_px = 30;
  SensorSettings sensor;
  sensor.speckle_grain_px = 1.5;
  const Photo a = render_photo(rig, result, options, sensor, 11);
  const Photo b = render_photo(rig, result, options, sensor, 11);
  const Photo c = render_photo(rig, result, options, sensor, 12);
  ASSERT_EQ(a.image.type(), CV_16U);
  EXPECT_EQ(cv::countNonZero(a.image != b.image), 0);
  // Shot noise of 30 e- ambient alone changes most pixels between seeds.
  EXPECT_GT(cv::countNonZero(a.image != c.image), 1000000);
}

// Speed is measured in bench/render_bench.cc, not here. Release only: 69 s under the
// sanitizers, whose pass the chaton's renderer tests cover on the same code.
TEST(PhotoRendererReleaseOnly, RoundBrilliantAddsUp) {
  const Rig rig = plane_rig();
  const forward::Stone stone =
      forward::make_cut("round_brilliant", {}, *forward::named_material("crown_glass"));
  const forward::TraceResult result = forward::trace_scene(stone, scene_for_rig(rig));
  ASSERT_GT(result.exit_beams.size(), 10u);
  RenderOptions options;
  options.ambient_e_per_px = 20;
  const Photo photo = render_photo(rig, result, options, SensorSettings{}, 3);
  double total = 0;
  image_centroid(photo.light.flux_w, &total);
  const EnergyTotals& t = photo.light.totals;
  EXPECT_NEAR(total, t.image_w, 1e-12 * t.screen_w);
  EXPECT_NEAR(t.image_w + t.outside_w + t.hole_w + t.masked_w, t.screen_w, 1e-12 * t.screen_w);
  EXPECT_NEAR(t.screen_w + t.not_on_screen_w, result.energy.exited_w,
              1e-12 * result.energy.input_w);
  // The renderer carries each exit cross-section to the screen itself; the tracer's own
  // screen centroid, projected, must agree for traces wholly in the image. A uniform patch
  // L px across images its centroid off the projected centroid by the map's second-order
  // term, ~ L^2 x 1.4e-3 / 12 px per px of size here (see the brute-force test): < 0.05 px
  // for L < 40 px.
  int compared = 0;
  for (const RenderedTrace& trace : photo.light.traces) {
    if (trace.visible) {
      EXPECT_TRUE(pixel_in_image(rig.camera, *trace.pixel));
    }
    const forward::ExitBeam& beam = result.exit_beams[static_cast<size_t>(trace.exit_beam)];
    if (!trace.visible || trace.outside_w > 1e-12 * trace.flux_w || trace.hole_w > 0) continue;
    Eigen::AlignedBox2d box;
    for (const Vector3d& p : beam.screen->polygon_in_rig)
      box.extend(*pixel_from_screen_point(rig, p));
    if (box.sizes().maxCoeff() > 40) continue;
    const Vector2d expected = *pixel_from_screen_point(rig, beam.screen->centroid_in_rig);
    EXPECT_LT((*trace.pixel - expected).norm(), 0.05) << trace.exit_beam;
    ++compared;
  }
  EXPECT_GT(compared, 500);
}

}  // namespace
}  // namespace facetlab::render
