#include "calib/split_check.h"

#include <gtest/gtest.h>

#include "calib_fixtures.h"

namespace facetlab::calib {
namespace {

using testing::chessboard;
using testing::images_of;
using testing::random_views;

TEST(SplitCheck, AGoodSetPasses) {
  const auto views = random_views(testing::small_camera(), chessboard(), 14, 21);
  CheckOptions options;
  options.intrinsics.model = DistortionModel::kFive;
  const CheckResult r = check_calibration(images_of(views), chessboard(), options);
  EXPECT_TRUE(r.pass) << (r.failures.empty() ? "" : r.failures.front());
  EXPECT_TRUE(r.agreement_pass);
  EXPECT_TRUE(r.outliers_pass);
  EXPECT_TRUE(r.noise_pass);
  EXPECT_GT(r.corner_noise_px, 0.0);
  EXPECT_EQ(r.half_a.views.size() + r.half_b.views.size(), 14u);
}

TEST(SplitCheck, OneViewFromAnotherLensFails) {
  auto views = random_views(testing::small_camera(), chessboard(), 14, 21);
  // View 5 taken with the lens's barrel distortion doubled (a zoom or focus change).
  rig::Camera other = testing::small_camera();
  other.distortion[0] = -0.24;
  views[5] = testing::render_view(other, chessboard(), Eigen::Vector3d(40, 30, 320), 30, 20, 99,
                                  "view5.png");
  CheckOptions options;
  options.intrinsics.model = DistortionModel::kFive;
  const CheckResult r = check_calibration(images_of(views), chessboard(), options);
  EXPECT_FALSE(r.pass);
  EXPECT_FALSE(r.failures.empty());
  EXPECT_FALSE(r.agreement_pass);
  EXPECT_FALSE(r.outliers_pass);
  EXPECT_FALSE(r.noise_pass);
}

// Release only: 28 calibrations of a wide-angle lens (about 15 s in Release).
TEST(SplitCheckReleaseOnly, ADistortionModelTooPoorFails) {
  const auto views = random_views(testing::rational_camera(), chessboard(), 14, 23);
  CheckOptions options;
  options.intrinsics.model = DistortionModel::kFive;
  const CheckResult five = check_calibration(images_of(views), chessboard(), options);
  EXPECT_FALSE(five.pass);
  EXPECT_FALSE(five.agreement_pass);
  options.intrinsics.model = DistortionModel::kEight;
  const CheckResult eight = check_calibration(images_of(views), chessboard(), options);
  EXPECT_TRUE(eight.pass) << (eight.failures.empty() ? "" : eight.failures.front());
}

}  // namespace
}  // namespace facetlab::calib
