#include "calib/screen_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>

#include "calib_fixtures.h"
#include "rig/rig_json.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::calib {
namespace {

rig::Rig lab_plane() {
  return rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
}

struct ScreenPhoto {
  cv::Mat image;
  render::BoardPlacement placement;
};

// The board printed on the plane screen of the thesis-sized rig (2000 x 2000 camera
// 170 mm from a screen 120 mm above the stone), photographed by its camera.
ScreenPhoto screen_photo(const rig::Rig& rig, const render::BoardSpec& spec, std::uint64_t seed) {
  render::BoardRenderOptions options;
  options.blur_sigma_px = 0.8;
  options.supersample = 8;
  ScreenPhoto photo;
  photo.placement = render::board_on_screen(rig, spec);
  photo.image = render::render_board(rig.camera, spec, photo.placement, options,
                                     testing::board_sensor(), seed)
                    .image;
  return photo;
}

double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * kDegPerRad;
}

// The camera pose against the truth, and the ray directions from the stone centre
// through a grid of pixels against the true rig's (rig::direction_from_pixel).
void expect_pose_and_rays(const ScreenPoseResult& r, const rig::Rig& truth,
                          double pose_tolerance_mm, double angle_tolerance_deg) {
  EXPECT_LT((r.rig_from_camera_translation_mm - truth.camera.rig_from_camera_translation_mm).norm(),
            pose_tolerance_mm);
  EXPECT_LT(rotation_error_deg(r.rig_from_camera_rotation, truth.camera.rig_from_camera_rotation),
            angle_tolerance_deg);
  EXPECT_LT((r.screen_normal_in_rig - truth.screen.normal_in_rig).norm(), 1e-12);
  rig::Rig calibrated = truth;
  calibrated.camera.rig_from_camera_rotation = r.rig_from_camera_rotation;
  calibrated.camera.rig_from_camera_translation_mm = r.rig_from_camera_translation_mm;
  double worst = 0;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector2d pixel(200 + 400 * i, 200 + 400 * j);
      const auto a = rig::direction_from_pixel(truth, pixel);
      const auto b = rig::direction_from_pixel(calibrated, pixel);
      ASSERT_TRUE(a && b);
      worst = std::max(worst, std::acos(std::min(1.0, a->dot(*b))) * kDegPerRad);
    }
  }
  EXPECT_LT(worst, 0.005);
}

TEST(ScreenPose, ChessboardOnThePlaneScreenGivesTheCameraPose) {
  const rig::Rig truth = lab_plane();
  // 13 x 10 inner corners (COLS + ROWS odd: the printed colours fix the listing).
  const render::BoardSpec spec = render::parse_board_spec("chessboard:13x10:5");
  const ScreenPhoto photo = screen_photo(truth, spec, 3);
  const ScreenPoseResult r =
      calibrate_screen_pose(photo.image, spec, truth.camera, {}, photo.placement,
                            Eigen::Vector3d::Zero(), ScreenPoseOptions{}, "screen.png");
  EXPECT_EQ(r.corners, 130);
  EXPECT_EQ(r.ordering, "printed colours (COLS + ROWS odd: one listing fits)");
  expect_pose_and_rays(r, truth, 0.02, 0.005);
  // The reported sigmas account for the errors made (within 3 sigma).
  EXPECT_GT(r.camera_centre_sigma_mm, 0.0);
  EXPECT_LT((r.rig_from_camera_translation_mm - truth.camera.rig_from_camera_translation_mm).norm(),
            3 * r.camera_centre_sigma_mm);
  EXPECT_LT(rotation_error_deg(r.rig_from_camera_rotation, truth.camera.rig_from_camera_rotation),
            3 * r.camera_rotation_sigma_deg);
  ASSERT_EQ(r.map_direction_sigma_deg.size(), 81u);
}

TEST(ScreenPose, ACharucoBoardNeedsNoColours) {
  const rig::Rig truth = lab_plane();
  const render::BoardSpec spec = render::parse_board_spec("charuco:15x11:8:5:DICT_5X5_100");
  const ScreenPhoto photo = screen_photo(truth, spec, 4);
  const ScreenPoseResult r =
      calibrate_screen_pose(photo.image, spec, truth.camera, {}, photo.placement,
                            Eigen::Vector3d::Zero(), ScreenPoseOptions{}, "screen.png");
  EXPECT_EQ(r.ordering, "corner ids (ChArUco: unambiguous)");
  expect_pose_and_rays(r, truth, 0.02, 0.005);
}

TEST(ScreenPose, ASymmetricChessboardNeedsAPrior) {
  const rig::Rig truth = lab_plane();
  const render::BoardSpec spec = render::parse_board_spec("chessboard:12x10:5");  // 12 + 10 even
  const ScreenPhoto photo = screen_photo(truth, spec, 5);
  try {
    calibrate_screen_pose(photo.image, spec, truth.camera, {}, photo.placement,
                          Eigen::Vector3d::Zero(), ScreenPoseOptions{}, "screen.png");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("screen.png: the chessboard is symmetric under a half turn", 0),
        0u)
        << e.what();
  }
  // A prior 30 mm off the truth picks the right one of the two (their camera centres lie
  // 210 mm apart).
  ScreenPoseOptions options;
  options.prior_camera_centre_in_rig =
      truth.camera.rig_from_camera_translation_mm + Eigen::Vector3d(20, 10, -20);
  const ScreenPoseResult r =
      calibrate_screen_pose(photo.image, spec, truth.camera, {}, photo.placement,
                            Eigen::Vector3d::Zero(), options, "screen.png");
  EXPECT_EQ(r.ordering, "nearest the prior camera centre (symmetric chessboard)");
  expect_pose_and_rays(r, truth, 0.02, 0.005);
}

TEST(ScreenPose, PlacementAxesMustBeOrthonormal) {
  const nlohmann::json good = {
      {"origin", {0, 0, 120}}, {"x_axis", {1, 0, 0}}, {"y_axis", {0, 0.7071068, -0.7071068}}};
  const render::BoardPlacement p = placement_from_json(good, "placement.json");
  EXPECT_NEAR(p.y_axis_in_rig.norm(), 1.0, 1e-15);
  const nlohmann::json skew = {
      {"origin", {0, 0, 120}}, {"x_axis", {1, 0, 0}}, {"y_axis", {0.1, 1, 0}}};
  try {
    placement_from_json(skew, "placement.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("placement.json: placement axes are not orthonormal", 0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace facetlab::calib
