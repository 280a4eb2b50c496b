#include "rig/camera_model.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "util/math.h"

namespace facetlab::rig {
namespace {

// The lenses of the shipped rigs (testdata/rigs) plus a thin-prism one and a 4-coefficient
// one, so each of OpenCV's 4-, 5-, 8- and 12-coefficient models is exercised.
struct Lens {
  const char* name;
  double f_px;
  std::vector<double> distortion;
  double max_radius;  // normalised undistorted radius the tests use (inside the fold)
};

std::vector<Lens> lenses() {
  return {
      {"four", 1500, {-0.12, 0.03, 0.001, -0.0005}, 1.2},
      {"lab_plane", 1100, {-0.08, 0.02, 0.0005, -0.0003, 0}, 1.5},
      {"lab_sphere", 900, {-0.2, 0.04, 0.0003, -0.0002, -0.002, 0.05, 0, 0}, 2.6},
      {"prism",
       1000,
       {-0.1, 0.01, 0.0004, 0.0002, 0.001, 0.02, 0.001, 0, 0.002, -0.0004, -0.001, 0.0003},
       1.3},
  };
}

PinholeCamera<double> camera_for(const Lens& lens) {
  Eigen::Matrix3d k;
  k << lens.f_px, 0, 999.5, 0, lens.f_px * 1.001, 1001.25, 0, 0, 1;
  return pinhole_camera(k, lens.distortion);
}

// The radius where d/dr [r R(r^2)] first stops being positive, by a brute-force scan of
// the radial factor (independent of the model code): where the radial map folds.
double fold_radius(const std::vector<double>& d) {
  auto k = [&](size_t i) { return i < d.size() ? d[i] : 0.0; };
  auto radial = [&](double r) {
    const double r2 = r * r;
    return r * (1 + k(0) * r2 + k(1) * r2 * r2 + k(4) * r2 * r2 * r2) /
           (1 + k(5) * r2 + k(6) * r2 * r2 + k(7) * r2 * r2 * r2);
  };
  double previous = 0.0;
  for (double r = 1e-4; r < 10.0; r += 1e-4) {
    const double value = radial(r);
    if (value <= previous) return r;
    previous = value;
  }
  return 10.0;
}

TEST(CameraModel, MatchesCvProjectPoints) {
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> lateral(-1.6, 1.6);
  std::uniform_real_distribution<double> depth(20.0, 800.0);
  for (const Lens& lens : lenses()) {
    const PinholeCamera<double> camera = camera_for(lens);
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 2000; ++i) {
      const double z = depth(random);
      points.emplace_back(lateral(random) * z, lateral(random) * z, z);
    }
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, lens.distortion, expected);
    double worst_px = 0.0;
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d pixel;
      ASSERT_TRUE(
          project_to_pixel(camera, Eigen::Vector3d(points[i].x, points[i].y, points[i].z), &pixel));
      worst_px =
          std::max(worst_px, std::hypot(pixel.x() - expected[i].x, pixel.y() - expected[i].y));
    }
    EXPECT_LE(worst_px, 1e-9) << lens.name;
  }
}

TEST(CameraModel, NoDistortionIsThePinholeClosedForm) {
  // u = fx X / Z + cx, v = fy Y / Z + cy.
  PinholeCamera<double> camera;
  camera.fx = 1200;
  camera.fy = 1250;
  camera.cx = 640.5;
  camera.cy = 480.25;
  Eigen::Vector2d pixel;
  ASSERT_TRUE(project_to_pixel(camera, Eigen::Vector3d(10, -20, 400), &pixel));
  EXPECT_NEAR(pixel.x(), 1200 * 10.0 / 400 + 640.5, 1e-12);
  EXPECT_NEAR(pixel.y(), 1250 * -20.0 / 400 + 480.25, 1e-12);
}

TEST(CameraModel, PointsNotInFrontAreRejected) {
  const PinholeCamera<double> camera = camera_for(lenses()[1]);
  Eigen::Vector2d pixel(-7, -7);
  EXPECT_FALSE(project_to_pixel(camera, Eigen::Vector3d(1, 2, 0), &pixel));
  EXPECT_FALSE(project_to_pixel(camera, Eigen::Vector3d(1, 2, -5), &pixel));
  EXPECT_FALSE(project_to_pixel(camera, Eigen::Vector3d(1, 2, NAN), &pixel));
  EXPECT_EQ(pixel, Eigen::Vector2d(-7, -7));
}

using Jet3 = ceres::Jet<double, 3>;

TEST(CameraModel, JetValueIsTheDoubleBitForBitAndDerivativesMatchDifferences) {
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> lateral(-1.4, 1.4);
  for (const Lens& lens : lenses()) {
    const PinholeCamera<double> camera = camera_for(lens);
    const PinholeCamera<Jet3> camera_jet = camera.cast<Jet3>();
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d point(lateral(random) * 300, lateral(random) * 300, 300.0);
      Eigen::Vector2d pixel;
      ASSERT_TRUE(project_to_pixel(camera, point, &pixel));
      Vec3<Jet3> point_jet;
      for (int a = 0; a < 3; ++a) point_jet[a] = Jet3(point[a], a);
      Vec2<Jet3> pixel_jet;
      ASSERT_TRUE(project_to_pixel(camera_jet, point_jet, &pixel_jet));
      EXPECT_EQ(std::memcmp(&pixel_jet.x().a, &pixel.x(), sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(&pixel_jet.y().a, &pixel.y(), sizeof(double)), 0);
      // Central differences, h = 1e-4 mm: truncation ~h^2 |f'''| and rounding ~1e-13/h,
      // both far below 1e-6 px/mm.
      for (int a = 0; a < 3; ++a) {
        const double h = 1e-4;
        Eigen::Vector2d plus;
        Eigen::Vector2d minus;
        ASSERT_TRUE(
            project_to_pixel(camera, Eigen::Vector3d(point + h * Eigen::Vector3d::Unit(a)), &plus));
        ASSERT_TRUE(project_to_pixel(camera, Eigen::Vector3d(point - h * Eigen::Vector3d::Unit(a)),
                                     &minus));
        const Eigen::Vector2d difference = (plus - minus) / (2 * h);
        EXPECT_NEAR(pixel_jet.x().v[a], difference.x(), 1e-6) << lens.name;
        EXPECT_NEAR(pixel_jet.y().v[a], difference.y(), 1e-6) << lens.name;
      }
    }
  }
}

TEST(CameraModel, DistortionJacobianMatchesAutomaticDifferentiation) {
  using Jet2 = ceres::Jet<double, 2>;
  std::mt19937_64 random(3);
  for (const Lens& lens : lenses()) {
    const PinholeCamera<double> camera = camera_for(lens);
    const PinholeCamera<Jet2> camera_jet = camera.cast<Jet2>();
    std::uniform_real_distribution<double> coordinate(-lens.max_radius / std::sqrt(2.0),
                                                      lens.max_radius / std::sqrt(2.0));
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d xy(coordinate(random), coordinate(random));
      const Eigen::Matrix2d jacobian = distortion_jacobian(camera.distortion, xy);
      const Vec2<Jet2> distorted =
          distort_normalised(camera_jet.distortion, Vec2<Jet2>(Jet2(xy.x(), 0), Jet2(xy.y(), 1)));
      for (int row = 0; row < 2; ++row) {
        for (int col = 0; col < 2; ++col) {
          EXPECT_NEAR(jacobian(row, col), distorted[row].v[col], 1e-12) << lens.name;
        }
      }
    }
  }
}

TEST(CameraModel, UndistortionInvertsDistortionInsideTheFold) {
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const Lens& lens : lenses()) {
    // The test radius must be inside the fold, where the model is invertible.
    ASSERT_LT(lens.max_radius, fold_radius(lens.distortion)) << lens.name;
    const PinholeCamera<double> camera = camera_for(lens);
    double worst_pixel_px = 0.0;
    double worst_preimage_px = 0.0;
    for (int i = 0; i < 3000; ++i) {
      // Uniform over the disc, plus its rim on purpose.
      const double r = i < 100 ? lens.max_radius : lens.max_radius * std::sqrt(unit(random));
      const double phi = 2 * kPi * unit(random);
      const Eigen::Vector2d xy(r * std::cos(phi), r * std::sin(phi));
      const Eigen::Vector2d pixel = pixel_from_normalised(camera, xy);
      Eigen::Vector2d recovered;
      ASSERT_TRUE(normalised_from_pixel(camera, pixel, &recovered)) << lens.name << " r " << r;
      worst_pixel_px =
          std::max(worst_pixel_px, (pixel_from_normalised(camera, recovered) - pixel).norm());
      worst_preimage_px = std::max(worst_preimage_px, (recovered - xy).norm() * camera.fx);
    }
    EXPECT_LE(worst_pixel_px, 1e-9) << lens.name;
    EXPECT_LE(worst_preimage_px, 1e-9) << lens.name;
  }
}

TEST(CameraModel, UndistortionFailsCleanlyBeyondTheFold) {
  // k1 = -0.5 alone: r (1 - r^2 / 2) peaks at r = sqrt(2/3) with distorted radius
  // sqrt(2/3) * 2/3 = 0.5443; a distorted radius of 0.56 has no preimage.
  PinholeCamera<double> camera;
  camera.fx = camera.fy = 1000;
  camera.cx = camera.cy = 500;
  camera.distortion[0] = -0.5;
  EXPECT_NEAR(fold_radius({-0.5, 0, 0, 0, 0}), std::sqrt(2.0 / 3.0), 2e-4);
  Eigen::Vector2d xy(7, 7);
  EXPECT_FALSE(normalised_from_pixel(camera, Eigen::Vector2d(500 + 560, 500), &xy));
  EXPECT_FALSE(normalised_from_pixel(camera, Eigen::Vector2d(500 + 1e6, 500 - 1e6), &xy));
  EXPECT_FALSE(normalised_from_pixel(camera, Eigen::Vector2d(NAN, 500), &xy));
  EXPECT_EQ(xy, Eigen::Vector2d(7, 7));
  // Projection refuses the folded branch too: x/z = 1 > sqrt(2/3) would land at
  // distorted radius 0.5, back over the image, though no ray there reaches the sensor.
  Eigen::Vector2d pixel_beyond(-7, -7);
  EXPECT_FALSE(project_to_pixel(camera, Eigen::Vector3d(100, 0, 100), &pixel_beyond));
  EXPECT_TRUE(project_to_pixel(camera, Eigen::Vector3d(80, 0, 100), &pixel_beyond));
  // Just inside the fold (preimage r = 0.8, distorted radius 0.8 (1 - 0.32) = 0.544) it
  // still inverts, though Newton's derivative there is nearly zero.
  const Eigen::Vector2d pixel = pixel_from_normalised(camera, Eigen::Vector2d(0.8, 0.0));
  EXPECT_NEAR(pixel.x(), 500 + 1000 * 0.544, 1e-9);
  ASSERT_TRUE(normalised_from_pixel(camera, pixel, &xy));
  EXPECT_NEAR(xy.x(), 0.8, 1e-12);
  EXPECT_NEAR(xy.y(), 0.0, 1e-12);
}

TEST(CameraModel, UndistortionJetDerivativesAreTheInverseJacobian) {
  // Implicit function theorem: d(x, y)/d(u, v) = J^-1 diag(1/fx, 1/fy) at the preimage.
  using Jet2 = ceres::Jet<double, 2>;
  for (const Lens& lens : lenses()) {
    const PinholeCamera<double> camera = camera_for(lens);
    const Eigen::Vector2d xy(0.55 * lens.max_radius, -0.6 * lens.max_radius);
    const Eigen::Vector2d pixel = pixel_from_normalised(camera, xy);
    Vec2<Jet2> recovered;
    ASSERT_TRUE(normalised_from_pixel(
        camera.cast<Jet2>(), Vec2<Jet2>(Jet2(pixel.x(), 0), Jet2(pixel.y(), 1)), &recovered));
    const Eigen::Matrix2d expected = distortion_jacobian(camera.distortion, xy).inverse() *
                                     Eigen::Vector2d(1 / camera.fx, 1 / camera.fy).asDiagonal();
    for (int row = 0; row < 2; ++row) {
      EXPECT_NEAR(recovered[row].a, xy[row], 1e-12) << lens.name;
      for (int col = 0; col < 2; ++col) {
        EXPECT_NEAR(recovered[row].v[col], expected(row, col), 1e-12) << lens.name;
      }
    }
  }
}

// The radial map of k1 = -0.5 alone: slope 1 - 1.5 r^2, zero at r^2 = 2/3 (closed form).
TEST(LensFold, ProofOfNoFoldReachesTheClosedFormFold) {
  std::array<double, kDistortionSlots> k{};
  k[0] = -0.5;
  EXPECT_TRUE(radial_slope_proven_positive(k, 0.0));
  EXPECT_TRUE(radial_slope_proven_positive(k, 0.6));
  EXPECT_TRUE(radial_slope_proven_positive(k, 0.66));  // slope 0.01 at the end
  EXPECT_FALSE(radial_slope_proven_positive(k, 2.0 / 3.0 + 1e-9));
  EXPECT_FALSE(radial_slope_proven_positive(k, 5.0));
  EXPECT_FALSE(radial_slope_proven_positive(k, NAN));
  EXPECT_FALSE(radial_slope_proven_positive(k, INFINITY));
  // A pole: R = 1 / (1 - r^2) rises on both sides of r = 1, but the map is not one branch.
  std::array<double, kDistortionSlots> pole{};
  pole[5] = -1.0;
  EXPECT_TRUE(radial_slope_proven_positive(pole, 0.9));
  EXPECT_FALSE(radial_slope_proven_positive(pole, 1.1));
}

TEST(LensFold, ProofNeverPassesAFoldTheBruteForceScanFinds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> k1(-0.6, 0.1), k2(-0.1, 0.2), k3(-0.05, 0.05),
      k456(-0.1, 0.3), r2_max(0.0, 4.0);
  int proven_clear = 0, clear_of_fold = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::vector<double> d = {k1(rng), k2(rng),   0,         0,
                                   k3(rng), k456(rng), k456(rng), k456(rng)};
    std::array<double, kDistortionSlots> k{};
    std::copy(d.begin(), d.end(), k.begin());
    const double b = r2_max(rng);
    const double fold = fold_radius(d);  // scan step 1e-4
    const bool clear = fold > 1.2 * std::sqrt(b) && fold < 10.0;
    clear_of_fold += clear;
    if (radial_slope_proven_positive(k, b)) {
      proven_clear += clear;
      EXPECT_GT(fold, std::sqrt(b) - 1e-4) << trial;
    }
  }
  // Not vacuous: most ranges ending well inside their lens's fold are proven.
  EXPECT_GE(proven_clear, clear_of_fold * 9 / 10);
  EXPECT_GT(clear_of_fold, 50);
}

TEST(LensFold, InsideLensFoldAgreesWithTheScanForEachOfSeveralLenses) {
  // More lenses than the per-thread memo holds, visited in turn, so remembered proofs are
  // evicted and looked up again; each answer must be the lens's own.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> k1(-0.6, 0.05), k2(-0.05, 0.15), unit(0.0, 1.0);
  std::vector<std::vector<double>> lens_distortions;
  for (int i = 0; i < 7; ++i) lens_distortions.push_back({k1(rng), k2(rng), 0, 0, 0});
  for (int pass = 0; pass < 300; ++pass) {
    const std::vector<double>& d = lens_distortions[pass % lens_distortions.size()];
    std::array<double, kDistortionSlots> k{};
    std::copy(d.begin(), d.end(), k.begin());
    const double fold = fold_radius(d);
    const double r = fold * (unit(rng) < 0.5 ? 0.3 + 0.69 * unit(rng) : 1.01 + unit(rng));
    if (fold >= 10.0) continue;  // no fold within the scan
    EXPECT_EQ(inside_lens_fold(k, r * r), r < fold) << pass << " r " << r << " fold " << fold;
  }
}

}  // namespace
}  // namespace facetlab::rig
