#pragma once

// The screen's pose, and from it the camera's pose in the rig frame, from one photo of a
// board on a plane screen whose placement in the rig frame the user states (PLACEMENT:
// OpenCV's object frame of the board in the rig frame). The board's pose in the camera
// frame comes from cv::solvePnP (refined by Levenberg-Marquardt); the camera pose is
// rig_from_board * board_from_camera.
//
// The chessboard's half-turn ambiguity: cv::findChessboardCorners may list a board's
// corners from either end (and, for a square board, from any side). Every listing is
// tried; those that make a mirrored board (the object frame's z toward the camera) are
// dropped, and of the rest the one whose printed colours fit is kept: the square between
// the first inner corners (centre (s/2, s/2)) is black, and the squares alternate. With
// COLS + ROWS odd the colours fit only one listing. With COLS + ROWS even a half turn
// maps the pattern onto itself; then the camera pose nearest a prior (an existing rig's)
// is kept, and without a prior it is an error. ChArUco corners carry their ids: no
// ambiguity.

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/board_detection.h"
#include "calib/camera_bundle.h"
#include "render/board_renderer.h"
#include "rig/rig.h"

namespace facetlab::calib {

// Reads {origin, x_axis, y_axis}; axes must be unit and perpendicular within 1e-4 (then
// made exactly orthonormal), else InputError "FILE: placement axes are not orthonormal".
render::BoardPlacement placement_from_json(const nlohmann::json& document, const std::string& file);
render::BoardPlacement read_placement_file(const std::string& path);

struct ScreenPoseOptions {
  DetectionOptions detection;
  std::optional<Eigen::Vector3d> prior_camera_centre_in_rig;  // resolves a symmetric board
  int uncertainty_grid = 9;  // pixels per side of the ray-direction uncertainty map
};

struct ScreenPoseResult {
  Eigen::Matrix3d rig_from_camera_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rig_from_camera_translation_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d screen_point_in_rig = Eigen::Vector3d::Zero();
  Eigen::Vector3d screen_normal_in_rig = Eigen::Vector3d::UnitZ();  // toward the stone
  BoardPose camera_from_board;
  int corners = 0;
  double rms_px = 0.0;
  double worst_px = 0.0;
  std::string ordering;  // how the corner listing was resolved
  // 1-sigma uncertainties, from the corner noise and the intrinsics' covariance.
  double camera_rotation_sigma_deg = 0.0;
  double camera_centre_sigma_mm = 0.0;
  // The ray direction's 1-sigma (deg) from the stone centre through each pixel of a grid.
  std::vector<Eigen::Vector2d> map_pixels;
  std::vector<double> map_direction_sigma_deg;
};

// `camera` carries the intrinsics (its pose is ignored); `intrinsics_covariance` may be
// empty (then only the corner noise counts). The stone centre is the rig origin unless
// given. Throws InputError for a board not found, a sphere of markers, or an unresolvable
// ambiguity.
ScreenPoseResult calibrate_screen_pose(const cv::Mat& image, const render::BoardSpec& spec,
                                       const rig::Camera& camera,
                                       const Eigen::MatrixXd& intrinsics_covariance,
                                       const render::BoardPlacement& placement,
                                       const Eigen::Vector3d& stone_centre_in_rig,
                                       const ScreenPoseOptions& options,
                                       const std::string& image_name);

}  // namespace facetlab::calib
