#include "calib/board_detection.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace facetlab::calib {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

cv::Ptr<cv::aruco::CharucoBoard> charuco_board(const BoardSpec& spec) {
  return cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_mm),
                                         static_cast<float>(spec.marker_mm),
                                         cv::aruco::getPredefinedDictionary(spec.dictionary_id));
}

const cv::TermCriteria kSubpixCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4);

BoardDetection detect_chessboard(const cv::Mat& grey, const BoardSpec& spec,
                                 const DetectionOptions& options) {
  BoardDetection out;
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(spec.cols, spec.rows);
  if (!cv::findChessboardCorners(
          grey, pattern, corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK)) {
    out.reason = "board not found";
    return out;
  }
  out.edge_width_px = cv::estimateChessboardSharpness(grey, pattern, corners)[0];
  if (out.edge_width_px > options.max_edge_width_px) {
    char text[120];
    std::snprintf(text, sizeof text, "blur: edges rise over %.1f px (limit %.1f)",
                  out.edge_width_px, options.max_edge_width_px);
    out.reason = text;
    return out;
  }
  const int half = options.subpix_half_window_px;
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1), kSubpixCriteria);
  const std::vector<Vector2d> object = render::board_corners_mm(spec);
  for (size_t i = 0; i < corners.size(); ++i) {
    out.ids.push_back(static_cast<int>(i));
    out.pixels.emplace_back(corners[i].x, corners[i].y);
    out.object_mm.emplace_back(object[i].x(), object[i].y(), 0.0);
  }
  out.found = true;
  return out;
}

BoardDetection detect_charuco(const cv::Mat& grey, const BoardSpec& spec,
                              const DetectionOptions& options) {
  BoardDetection out;
  const cv::Ptr<cv::aruco::CharucoBoard> board = charuco_board(spec);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, board->dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) {
    out.reason = "board not found";
    return out;
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (!marker_ids.empty()) {
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, corners, ids);
  }
  const std::string layout =
      spec.rows % 2 == 0
          ? "; the markers do not fit this board's layout: OpenCV 4.6 places the markers of "
            "boards with an even number of rows differently from older versions and other "
            "tools; print a board with an odd number of rows"
          : "; the markers do not fit this board's layout (check the board's size and dictionary)";
  if (static_cast<int>(ids.size()) < options.min_corners) {
    out.reason = "too few corners: " + std::to_string(ids.size()) + " found, " +
                 std::to_string(options.min_corners) + " needed";
    if (!(charuco_layout_misfit(grey, spec) < 0.5)) out.reason += layout;
    return out;
  }
  if (!(charuco_layout_misfit(grey, spec) < 0.5)) {
    out.reason = "markers out of place" + layout;
    return out;
  }
  // The window must stay inside the white margin between a corner and the markers next
  // to it, (square - marker) / 2 wide, or the marker's edges pull the corner.
  std::vector<double> spacing;
  for (size_t i = 0; i < corners.size(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < corners.size(); ++j) {
      if (j != i)
        nearest = std::min(nearest, static_cast<double>(cv::norm(corners[i] - corners[j])));
    }
    spacing.push_back(nearest);
  }
  std::nth_element(spacing.begin(), spacing.begin() + static_cast<long>(spacing.size() / 2),
                   spacing.end());
  const double margin_px =
      spacing[spacing.size() / 2] * (spec.square_mm - spec.marker_mm) / (2 * spec.square_mm);
  const int half =
      std::max(2, std::min(options.subpix_half_window_px, static_cast<int>(0.8 * margin_px)));
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1), kSubpixCriteria);
  for (size_t i = 0; i < ids.size(); ++i) {
    const cv::Point3f& p = board->chessboardCorners.at(static_cast<size_t>(ids[i]));
    out.ids.push_back(ids[i]);
    out.pixels.emplace_back(corners[i].x, corners[i].y);
    out.object_mm.emplace_back(p.x, p.y, 0.0);
  }
  out.found = true;
  return out;
}

}  // namespace

cv::Mat grey_8bit(const cv::Mat& image) {
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  if (grey.depth() != CV_8U) {
    double max_value = 0;
    cv::minMaxLoc(grey, nullptr, &max_value);
    cv::Mat scaled;
    grey.convertTo(scaled, CV_8U, max_value > 0 ? 255.0 / max_value : 1.0);
    grey = scaled;
  }
  return grey;
}

BoardDetection detect_board(const cv::Mat& image, const BoardSpec& spec,
                            const DetectionOptions& options) {
  const cv::Mat grey = grey_8bit(image);
  BoardDetection out = spec.kind == BoardSpec::Kind::kChessboard
                           ? detect_chessboard(grey, spec, options)
                           : detect_charuco(grey, spec, options);
  if (out.found && static_cast<int>(out.pixels.size()) < options.min_corners) {
    out.found = false;
    out.reason = "too few corners: " + std::to_string(out.pixels.size()) + " found, " +
                 std::to_string(options.min_corners) + " needed";
  }
  return out;
}

void refine_corners_from_prediction(const cv::Mat& image, const std::vector<Vector2d>& predicted,
                                    const DetectionOptions& options, double max_shift_px,
                                    BoardDetection* detection) {
  const cv::Mat grey = grey_8bit(image);
  // The smallest distance between predicted corners bounds the window.
  double spacing = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < predicted.size(); ++i) {
    for (size_t j = i + 1; j < predicted.size(); ++j) {
      spacing = std::min(spacing, (predicted[i] - predicted[j]).norm());
    }
  }
  const int half = std::max(
      2, std::min(options.subpix_half_window_px, static_cast<int>(std::floor(0.4 * spacing))));
  std::vector<cv::Point2f> corners;
  for (const Vector2d& p : predicted) {
    corners.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1), kSubpixCriteria);
  for (size_t i = 0; i < corners.size(); ++i) {
    const Vector2d refined(corners[i].x, corners[i].y);
    if ((refined - predicted[i]).norm() <= max_shift_px) detection->pixels[i] = refined;
  }
}

double charuco_layout_misfit(const cv::Mat& image, const BoardSpec& spec) {
  const cv::Ptr<cv::aruco::CharucoBoard> board = charuco_board(spec);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey_8bit(image), board->dictionary, marker_corners, marker_ids);
  std::vector<cv::Point2f> object;
  std::vector<cv::Point2f> pixels;
  std::vector<double> sides_px;
  for (size_t m = 0; m < marker_ids.size(); ++m) {
    const auto where = std::find(board->ids.begin(), board->ids.end(), marker_ids[m]);
    if (where == board->ids.end()) continue;
    const auto& points = board->objPoints[static_cast<size_t>(where - board->ids.begin())];
    for (size_t c = 0; c < 4; ++c) {
      object.emplace_back(points[c].x, points[c].y);
      pixels.push_back(marker_corners[m][c]);
      sides_px.push_back(cv::norm(marker_corners[m][c] - marker_corners[m][(c + 1) % 4]));
    }
  }
  if (object.size() < 16) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(sides_px.begin(), sides_px.begin() + static_cast<long>(sides_px.size() / 2),
                   sides_px.end());
  const double square_px = sides_px[sides_px.size() / 2] * spec.square_mm / spec.marker_mm;
  const cv::Mat h = cv::findHomography(object, pixels, 0);
  if (h.empty()) return std::numeric_limits<double>::infinity();
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(object, mapped, h);
  double sum = 0;
  for (size_t i = 0; i < mapped.size(); ++i) {
    const cv::Point2f d = mapped[i] - pixels[i];
    sum += d.dot(d);
  }
  return std::sqrt(sum / static_cast<double>(mapped.size())) / square_px;
}

}  // namespace facetlab::calib
