#pragma once

// Intrinsic calibration from board images: detection with rejection reasons, the view
// set's geometry checks, OpenCV's calibrateCamera as the start, a Ceres refinement with
// the intrinsics' covariance, a second corner refinement with the first solve's lens, and
// the choice between OpenCV's 5- and 8-coefficient distortion models by held-out views.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/board_detection.h"
#include "calib/camera_bundle.h"
#include "rig/rig.h"

namespace facetlab::calib {

struct NamedImage {
  std::string name;  // for messages: the file name
  cv::Mat image;
};

enum class DistortionModel { kAuto, kFive, kEight };

struct IntrinsicsOptions {
  DetectionOptions detection;
  DistortionModel model = DistortionModel::kAuto;
  int min_views = 6;                    // fewer good views is an error
  double outlier_view_factor = 3.0;     // a view whose RMS exceeds this x the median ...
  double outlier_view_floor_px = 0.3;   // ... and this is rejected as outliers
  double min_normal_spread_deg = 5.0;   // all board normals within this: parallel boards
  double min_coverage_fraction = 0.25;  // corners' bounding box below this share: centre only
  int folds = 5;                        // cross-validation folds (at most one per view)
  double richer_model_gain = 0.02;      // 8 coefficients need a held-out RMS this much lower
  bool second_refinement = true;
};

struct ViewReport {
  std::string name;
  int corners = 0;
  double rms_px = 0.0;
  double worst_px = 0.0;
  BoardPose pose;  // camera_from_board
};

struct RejectedView {
  std::string name;
  std::string reason;
};

struct ModelScore {
  int coefficients = 0;
  double training_rms_px = 0.0;
  double heldout_rms_px = 0.0;  // NaN if not cross-validated
};

struct IntrinsicsResult {
  rig::Camera camera;  // rig_from_camera identity
  IntrinsicsVector intrinsics;
  Eigen::MatrixXd covariance;  // of intrinsics
  double rms_px = 0.0;
  double residual_sigma_px = 0.0;  // per coordinate
  std::vector<ViewReport> views;
  std::vector<RejectedView> rejected;
  std::vector<ModelScore> model_scores;
  int corners = 0;
  std::vector<std::string> notes;  // e.g. the ChArUco layout warning
};

// Detected views (found) in the images' order, plus the rejections. Throws InputError for
// images of different sizes.
struct DetectedViews {
  cv::Size image_size;
  std::vector<std::string> names;
  std::vector<BoardDetection> detections;
  std::vector<RejectedView> rejected;
};
DetectedViews detect_views(const std::vector<NamedImage>& images, const BoardSpec& spec,
                           const DetectionOptions& options);

// Throws InputError "degenerate view set: ..." for boards all parallel or all near the
// centre, and "too few good views" below options.min_views.
void check_view_set(const DetectedViews& views, const IntrinsicsOptions& options);

// The calibration of detected views with a fixed coefficient count (5 or 8), with
// outlier-view rejection (reported) but no model choice.
IntrinsicsResult calibrate_detected(const DetectedViews& views, int coefficients,
                                    const IntrinsicsOptions& options, bool reject_outliers,
                                    const std::vector<NamedImage>* images_for_refinement);

// Held-out reprojection RMS: folds of views, each calibrated from the others, scored by
// the other views' fit with a free pose (solvePnP) and the fold's intrinsics.
double heldout_rms_px(const DetectedViews& views, int coefficients, int folds);

// The whole command: detection, checks, model choice, final solve.
IntrinsicsResult calibrate_intrinsics(const std::vector<NamedImage>& images, const BoardSpec& spec,
                                      const IntrinsicsOptions& options);

}  // namespace facetlab::calib
