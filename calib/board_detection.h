#pragma once

// Finding a calibration board's inner corners in an image: a chessboard through
// cv::findChessboardCorners + cv::cornerSubPix, a ChArUco board through cv::aruco (the
// pre-4.7 API of OpenCV 4.6). A view that fails says why, so the caller can report it.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/board_renderer.h"

namespace facetlab::calib {

using render::BoardSpec;

struct BoardDetection {
  bool found = false;
  std::string reason;                      // why not found ("board not found", ...)
  std::vector<int> ids;                    // index into render::board_corners_mm(spec)
  std::vector<Eigen::Vector2d> pixels;     // detected corners, OpenCV pixel convention
  std::vector<Eigen::Vector3d> object_mm;  // the same corners in the board's object frame
  double edge_width_px = 0.0;              // chessboard: 10-90 % edge rise (0 if not measured)
};

struct DetectionOptions {
  int min_corners = 12;            // fewer found corners reject the view
  double max_edge_width_px = 6.0;  // a chessboard whose edges rise over more is blurred
  int subpix_half_window_px = 5;   // cornerSubPix window half-size
};

// Converts colour and 16-bit images to 8-bit grey (16-bit scaled by its maximum).
cv::Mat grey_8bit(const cv::Mat& image);

BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec,
                            const DetectionOptions& options);

// The second corner refinement: cornerSubPix started at `predicted` (the first solve's
// projection of each detected corner), with a window no larger than 0.4 of the local
// square size so that it never reaches a neighbouring corner. Corners that move more than
// `max_shift_px` from the prediction keep their first position.
void refine_corners_from_prediction(const cv::Mat& image,
                                    const std::vector<Eigen::Vector2d>& predicted,
                                    const DetectionOptions& options, double max_shift_px,
                                    BoardDetection* detection);

// ChArUco: whether the markers found fit this board's layout. OpenCV 4.6 moved the
// markers of boards with an even number of rows to other squares than older versions and
// other generators use; such a print shows markers where this layout has none. Returns the
// RMS of a homography fitted to the marker corners by their ids, in square sizes: a few
// hundredths for a matching board (more under strong lens distortion, which a homography
// does not model), several for another layout. detect_board rejects a view above 0.5.
// NaN with fewer than 4 markers.
double charuco_layout_misfit(const cv::Mat& image, const BoardSpec& spec);

}  // namespace facetlab::calib
