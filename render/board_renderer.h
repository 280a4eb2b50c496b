#pragma once

// Calibration images with known truth: a chessboard or ChArUco board (docs/formats.md BOARD
// spec) printed on the screen or held in front of the camera, photographed by the rig's
// camera. Inverse mapping: each pixel's ray (lens distortion inverted) meets the board
// plane, where the printed pattern is looked up; pixels whose corners disagree on the
// colour are supersampled on jittered strata. The true corners are the board's object points
// projected by the same camera model.

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/sensor_model.h"
#include "rig/rig.h"

namespace facetlab::render {

struct BoardSpec {
  enum class Kind { kChessboard, kCharuco };
  Kind kind = Kind::kChessboard;
  int cols = 0;  // chessboard: inner corners along x; ChArUco: squares along x
  int rows = 0;  // chessboard: inner corners along y; ChArUco: squares along y
  double square_mm = 0.0;
  double marker_mm = 0.0;  // ChArUco only
  std::string dictionary;  // ChArUco only, e.g. DICT_5X5_100
  int dictionary_id = -1;  // cv::aruco::PREDEFINED_DICTIONARY_NAME
};

// "chessboard:COLSxROWS:SQUARE_MM" or "charuco:SXxSY:SQUARE_MM:MARKER_MM:DICT". Throws
// InputError ("board 'TEXT': problem").
BoardSpec parse_board_spec(const std::string& text);
std::string board_spec_text(const BoardSpec& spec);

// The board's inner corners in OpenCV's object frame (mm, z = 0), in OpenCV's order:
// chessboard corner (i, j) at (i s, j s), index j cols + i; ChArUco corner id
// y (SX - 1) + x at ((x + 1) s, (y + 1) s).
std::vector<Eigen::Vector2d> board_corners_mm(const BoardSpec& spec);

// PLACEMENT (docs/formats.md): the object frame in the rig frame. Axes unit and perpendicular.
struct BoardPlacement {
  Eigen::Vector3d origin_in_rig = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_axis_in_rig = Eigen::Vector3d::UnitX();
  Eigen::Vector3d y_axis_in_rig = Eigen::Vector3d::UnitY();
};
void validate_placement(const BoardPlacement& placement);  // InputError
nlohmann::json placement_to_json(const BoardPlacement& placement);

// The board printed on a plane screen, centred where the camera's principal ray meets it,
// x along the rig's x axis projected into the screen. Throws InputError for a sphere screen.
BoardPlacement board_on_screen(const rig::Rig& rig, const BoardSpec& spec);
// A hand-held board: centred at `centre_in_rig`, facing the camera, tilted by tilt_deg
// about its own x axis and turned by turn_deg about the line of sight.
BoardPlacement board_facing_camera(const rig::Rig& rig, const BoardSpec& spec,
                                   const Eigen::Vector3d& centre_in_rig, double tilt_deg,
                                   double turn_deg);

struct BoardRenderOptions {
  int supersample = 16;        // samples per pixel side where the pattern changes
  double blur_sigma_px = 1.0;  // lens blur, Gaussian sigma in px
  double white_e = 12000.0;    // photo-electrons from white paper
  double black = 0.04;         // reflectance of the print, relative to the paper
  double background = 0.35;    // what lies beyond the paper (the screen, the room)
};

struct BoardImage {
  cv::Mat image;                                              // CV_8U or CV_16U, as the sensor says
  std::vector<std::optional<Eigen::Vector2d>> corner_pixels;  // true, per board corner
};

BoardImage render_board(const rig::Camera& camera, const BoardSpec& spec,
                        const BoardPlacement& placement, const BoardRenderOptions& options,
                        const SensorSettings& sensor, std::uint64_t seed);

// facetlab.board_truth/1: board spec, placement, camera, corners {id, object_mm, pixel}.
nlohmann::json board_truth_to_json(const rig::Camera& camera, const BoardSpec& spec,
                                   const BoardPlacement& placement, const BoardImage& image,
                                   std::uint64_t seed);

}  // namespace facetlab::render
