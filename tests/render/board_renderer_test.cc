#include "render/board_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "rig/rig_json.h"
#include "tests/render/lab_rig.h"
#include "util/error.h"

namespace facetlab::render {

using rig::Rig;
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

SensorSettings board_sensor() {
  SensorSettings sensor;
  sensor.bits = 8;
  sensor.noise = true;
  return sensor;
}

// Detected corners against the truth, allowing for the orders OpenCV may report a board's
// corners in (its pattern is symmetric under a half turn, and a board seen from behind is
// mirrored): the order among reversed rows and/or columns that fits best is used.
double max_corner_error_px(const std::vector<cv::Point2f>& found,
                           const std::vector<std::optional<Vector2d>>& truth, int cols, int rows) {
  double best = std::numeric_limits<double>::infinity();
  for (int flip = 0; flip < 4; ++flip) {
    double worst = 0;
    for (int j = 0; j < rows; ++j) {
      for (int i = 0; i < cols; ++i) {
        const int ti = (flip & 1) ? cols - 1 - i : i;
        const int tj = (flip & 2) ? rows - 1 - j : j;
        const cv::Point2f& f = found[static_cast<size_t>(j * cols + i)];
        worst = std::max(worst,
                         (Vector2d(f.x, f.y) - *truth[static_cast<size_t>(tj * cols + ti)]).norm());
      }
    }
    best = std::min(best, worst);
  }
  return best;
}

// OpenCV's detector with the refinement its calibration samples use.
std::vector<cv::Point2f> detect_chessboard(const cv::Mat& image, const BoardSpec& spec) {
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(image, cv::Size(spec.cols, spec.rows), corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return {};
  }
  cv::cornerSubPix(image, corners, cv::Size(7, 7), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  return corners;
}

TEST(BoardRenderer, ParsesTheContractsBoardSpecs) {
  const BoardSpec chess = parse_board_spec("chessboard:9x6:12.5");
  EXPECT_EQ(chess.kind, BoardSpec::Kind::kChessboard);
  EXPECT_EQ(chess.cols, 9);
  EXPECT_EQ(chess.rows, 6);
  EXPECT_EQ(chess.square_mm, 12.5);
  EXPECT_EQ(board_spec_text(chess), "chessboard:9x6:12.5");
  const BoardSpec charuco = parse_board_spec("charuco:7x5:20:15:DICT_5X5_100");
  EXPECT_EQ(charuco.kind, BoardSpec::Kind::kCharuco);
  EXPECT_EQ(charuco.marker_mm, 15.0);
  EXPECT_EQ(charuco.dictionary_id, cv::aruco::DICT_5X5_100);
  EXPECT_EQ(board_corners_mm(charuco).size(), 24u);           // (7 - 1) x (5 - 1)
  EXPECT_EQ(board_corners_mm(charuco)[7], Vector2d(40, 40));  // id 7 = (x 1, y 1)
  for (const char* bad : {"", "chessboard", "chessboard:9x6", "chessboard:9x:12",
                          "chessboard:9x6:-1", "chessboard:1x6:10", "chessboard:9x6:12:3",
                          "circles:4x11:20", "charuco:7x5:20:25:DICT_5X5_100",
                          "charuco:7x5:20:15:DICT_9X9", "charuco:30x30:20:15:DICT_4X4_50"}) {
    EXPECT_THROW(parse_board_spec(bad), InputError) << bad;
  }
}

TEST(BoardRenderer, ChessboardOnTheScreenIsFoundAtItsTrueCorners) {
  // The lab camera (barrel distortion, 37 degree oblique view of the screen) sees a 9 x 6
  // chessboard of 12 mm squares printed on the screen. OpenCV's detector + cornerSubPix
  // on the noisy 8-bit photo must land within 0.1 px of the projected true corners.
  const Rig rig = plane_rig();
  const BoardSpec spec = parse_board_spec("chessboard:9x6:12");
  const BoardPlacement placement = board_on_screen(rig, spec);
  // The board lies in the screen plane.
  EXPECT_NEAR((placement.origin_in_rig - rig.screen.point_in_rig).dot(rig.screen.normal_in_rig), 0,
              1e-9);
  const BoardImage board = render_board(rig.camera, spec, placement, {}, board_sensor(), 1);
  const std::vector<cv::Point2f> found = detect_chessboard(board.image, spec);
  ASSERT_EQ(found.size(), 54u);
  const double error = max_corner_error_px(found, board.corner_pixels, spec.cols, spec.rows);
  std::printf("chessboard on screen: max corner error %.4f px\n", error);
  EXPECT_LT(error, 0.1);
}

// Release only: 92 s under the sanitizers; the board renderer and corner finder are
// sanitized by the chessboard and ChArUco tests above.
TEST(BoardRendererReleaseOnly, HandHeldChessboardAtTiltedPosesIsFoundAtItsTrueCorners) {
  const Rig rig = plane_rig();
  const BoardSpec spec = parse_board_spec("chessboard:8x5:10");
  const Vector3d camera_centre = rig.camera.rig_from_camera_translation_mm;
  const Vector3d axis = rig.camera.rig_from_camera_rotation.col(2);
  for (const auto& [distance_mm, tilt_deg, turn_deg, off_axis_mm] :
       std::vector<std::tuple<double, double, double, double>>{
           {150, 0, 0, 0}, {160, 30, 10, 20}, {140, -35, -20, -30}, {180, 20, 45, 40}}) {
    const Vector3d side = rig.camera.rig_from_camera_rotation.col(0);
    const BoardPlacement placement = board_facing_camera(
        rig, spec, camera_centre + distance_mm * axis + off_axis_mm * side, tilt_deg, turn_deg);
    const BoardImage board = render_board(rig.camera, spec, placement, {}, board_sensor(), 2);
    const std::vector<cv::Point2f> found = detect_chessboard(board.image, spec);
    ASSERT_EQ(found.size(), 40u) << tilt_deg;
    const double error = max_corner_error_px(found, board.corner_pixels, spec.cols, spec.rows);
    std::printf("hand-held chessboard tilt %g turn %g: max corner error %.4f px\n", tilt_deg,
                turn_deg, error);
    EXPECT_LT(error, 0.1) << tilt_deg << " " << turn_deg;
  }
}

// Release only: 32 s under the sanitizers, where the chessboard test runs the same renderer.
TEST(BoardRendererReleaseOnly, CharucoBoardCornersAreFoundByIdAtTheirTrueCorners) {
  const Rig rig = plane_rig();
  const BoardSpec spec = parse_board_spec("charuco:7x5:16:12:DICT_5X5_100");
  const BoardPlacement placement = board_on_screen(rig, spec);
  const BoardImage board = render_board(rig.camera, spec, placement, {}, board_sensor(), 3);
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(spec.dictionary_id);
  const cv::Ptr<cv::aruco::CharucoBoard> cv_board =
      cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_mm),
                                      static_cast<float>(spec.marker_mm), dictionary);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(board.image, dictionary, marker_corners, marker_ids);
  EXPECT_EQ(marker_ids.size(), 17u);  // 7 x 5 / 2 markers
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, board.image, cv_board, corners,
                                       ids);
  ASSERT_EQ(ids.size(), 24u);
  // Our object points are OpenCV's.
  for (size_t id = 0; id < cv_board->chessboardCorners.size(); ++id) {
    EXPECT_EQ(board_corners_mm(spec)[id].x(), cv_board->chessboardCorners[id].x);
    EXPECT_EQ(board_corners_mm(spec)[id].y(), cv_board->chessboardCorners[id].y);
  }
  // OpenCV 4.6's ChArUco refinement returns corners shifted by +0.5 px in u and v: it
  // shifts the points by -0.5 before cornerSubPix and by +0.5 after, though cornerSubPix
  // works in pixel-centre coordinates (opencv_contrib PR #3024 added the shift; opencv PR
  // #28380, "Fix ~0.5px systematic offset in CharucoDetector subpixel refinement", removed
  // it). Check the shift, then the corners with it taken off.
  Vector2d mean_offset = Vector2d::Zero();
  for (size_t k = 0; k < ids.size(); ++k) {
    mean_offset +=
        Vector2d(corners[k].x, corners[k].y) - *board.corner_pixels.at(static_cast<size_t>(ids[k]));
  }
  mean_offset /= static_cast<double>(ids.size());
  EXPECT_NEAR(mean_offset.x(), 0.5, 0.05);
  EXPECT_NEAR(mean_offset.y(), 0.5, 0.05);
  // cv::aruco 4.6 sizes its refinement window from the markers' spacing; refined as the
  // chessboard is (cornerSubPix, 7 x 7), the corners found by id match the truth by id.
  std::vector<cv::Point2f> refined;
  for (const cv::Point2f& c : corners) refined.push_back(c - cv::Point2f(0.5f, 0.5f));
  cv::cornerSubPix(board.image, refined, cv::Size(7, 7), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  double worst = 0;
  for (size_t k = 0; k < ids.size(); ++k) {
    const Vector2d truth = *board.corner_pixels.at(static_cast<size_t>(ids[k]));
    worst = std::max(worst, (Vector2d(refined[k].x, refined[k].y) - truth).norm());
  }
  std::printf("charuco on screen: max corner error %.4f px\n", worst);
  EXPECT_LT(worst, 0.1);
}

TEST(BoardRenderer, BadPlacementIsAnInputError) {
  const Rig rig = plane_rig();
  const BoardSpec spec = parse_board_spec("chessboard:4x3:10");
  BoardPlacement placement;
  placement.y_axis_in_rig = Vector3d(1, 1, 0);
  EXPECT_THROW(render_board(rig.camera, spec, placement, {}, board_sensor(), 1), InputError);
  Rig sphere = rig;
  sphere.screen.kind = forward::Screen::Kind::kSphere;
  EXPECT_THROW(board_on_screen(sphere, spec), InputError);
}

}  // namespace
}  // namespace facetlab::render
