#include "calib/intrinsics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>

#include "calib/number_text.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::calib {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

struct CvViews {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> pixels;
};

CvViews cv_views(const std::vector<BoardDetection>& detections, const std::vector<size_t>& which) {
  CvViews out;
  for (size_t index : which) {
    const BoardDetection& d = detections[index];
    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> pixels;
    for (size_t i = 0; i < d.pixels.size(); ++i) {
      object.emplace_back(static_cast<float>(d.object_mm[i].x()),
                          static_cast<float>(d.object_mm[i].y()), 0.0f);
      pixels.emplace_back(static_cast<float>(d.pixels[i].x()), static_cast<float>(d.pixels[i].y()));
    }
    out.object.push_back(object);
    out.pixels.push_back(pixels);
  }
  return out;
}

struct CvSolution {
  cv::Mat k_matrix;
  cv::Mat distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms_px = 0.0;
};

const cv::TermCriteria kCalibrateCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 300,
                                          1e-12);

// The 8-coefficient model starts from the 5-coefficient solution (rational terms zero):
// from OpenCV's distortion-free start its LM stalls on strong lenses.
CvSolution cv_calibrate(const CvViews& views, cv::Size size, int coefficients) {
  CvSolution s;
  s.rms_px = cv::calibrateCamera(views.object, views.pixels, size, s.k_matrix, s.distortion,
                                 s.rvecs, s.tvecs, 0, kCalibrateCriteria);
  if (coefficients == 8) {
    cv::Mat distortion = cv::Mat::zeros(1, 8, CV_64F);
    for (int i = 0; i < 5; ++i)
      distortion.at<double>(0, i) = s.distortion.reshape(1, 1).at<double>(0, i);
    s.distortion = distortion;
    s.rms_px = cv::calibrateCamera(
        views.object, views.pixels, size, s.k_matrix, s.distortion, s.rvecs, s.tvecs,
        cv::CALIB_RATIONAL_MODEL | cv::CALIB_USE_INTRINSIC_GUESS, kCalibrateCriteria);
  }
  return s;
}

IntrinsicsVector intrinsics_from_cv(const cv::Mat& k, const cv::Mat& distortion, int coefficients) {
  IntrinsicsVector v = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2),
                        k.at<double>(1, 2)};
  const cv::Mat d = distortion.reshape(1, 1);
  for (int i = 0; i < coefficients; ++i) v.push_back(i < d.cols ? d.at<double>(0, i) : 0.0);
  return v;
}

std::vector<size_t> all_indices(size_t n) {
  std::vector<size_t> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = i;
  return out;
}

// The largest angle between two boards' normals, from a first calibrateCamera (k3 held
// at zero for robustness): parallel boards stay parallel in any solution of theirs,
// whatever focal length it settles on. A solve that fails counts as degenerate (0).
double normal_spread_deg(const DetectedViews& views) {
  const CvViews cv = cv_views(views.detections, all_indices(views.detections.size()));
  cv::Mat k, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::calibrateCamera(cv.object, cv.pixels, views.image_size, k, distortion, rvecs, tvecs,
                        cv::CALIB_FIX_K3);
  } catch (const cv::Exception&) {
    return 0.0;
  }
  std::vector<Vector3d> normals;
  for (const cv::Mat& rvec : rvecs) {
    cv::Mat r;
    cv::Rodrigues(rvec, r);
    const Vector3d n(r.at<double>(0, 2), r.at<double>(1, 2), r.at<double>(2, 2));
    if (!n.allFinite()) return 0.0;
    normals.push_back(n);
  }
  double spread = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    for (size_t j = i + 1; j < normals.size(); ++j) {
      spread =
          std::max(spread, std::acos(std::clamp(std::abs(normals[i].dot(normals[j])), 0.0, 1.0)));
    }
  }
  return spread * kDegPerRad;
}

double coverage_fraction(const DetectedViews& views) {
  Eigen::AlignedBox2d box;
  for (const BoardDetection& d : views.detections) {
    for (const Vector2d& p : d.pixels) box.extend(p);
  }
  if (box.isEmpty()) return 0.0;
  return box.volume() / (static_cast<double>(views.image_size.width) * views.image_size.height);
}

}  // namespace

DetectedViews detect_views(const std::vector<NamedImage>& images, const BoardSpec& spec,
                           const DetectionOptions& options) {
  DetectedViews out;
  for (size_t i = 0; i < images.size(); ++i) {
    const NamedImage& named = images[i];
    if (named.image.empty()) throw InputError(located(named.name, "", "not a readable image"));
    if (i == 0) out.image_size = named.image.size();
    if (named.image.size() != out.image_size) {
      throw InputError(located(named.name, "",
                               "image size " + std::to_string(named.image.cols) + "x" +
                                   std::to_string(named.image.rows) + " differs from " +
                                   images[0].name + "'s " + std::to_string(out.image_size.width) +
                                   "x" + std::to_string(out.image_size.height)));
    }
    BoardDetection d = detect_board(named.image, spec, options);
    if (!d.found) {
      out.rejected.push_back({named.name, d.reason + " (image " + std::to_string(i + 1) + ")"});
      continue;
    }
    out.names.push_back(named.name);
    out.detections.push_back(std::move(d));
  }
  return out;
}

void check_view_set(const DetectedViews& views, const IntrinsicsOptions& options) {
  const int good = static_cast<int>(views.detections.size());
  if (good < options.min_views) {
    std::string why;
    for (const RejectedView& r : views.rejected)
      why += (why.empty() ? "" : "; ") + r.name + ": " + r.reason;
    throw InputError(located("images", "",
                             "too few good views: " + std::to_string(good) + " with the board, " +
                                 std::to_string(options.min_views) + " needed" +
                                 (why.empty() ? "" : " (" + why + ")")));
  }
  const double spread = normal_spread_deg(views);
  if (spread < options.min_normal_spread_deg) {
    throw InputError(located("images", "",
                             "degenerate view set: all boards are parallel (normals within " +
                                 fixed_text(spread, 2) + " deg of each other, " +
                                 fixed_text(options.min_normal_spread_deg, 1) +
                                 " needed); tilt the board by 20-45 deg in several views"));
  }
  const double coverage = coverage_fraction(views);
  if (coverage < options.min_coverage_fraction) {
    throw InputError(located("images", "",
                             "degenerate view set: all boards are near the centre (the corners "
                             "span " +
                                 fixed_text(100 * coverage, 1) + " % of the image, " +
                                 fixed_text(100 * options.min_coverage_fraction, 0) +
                                 " % needed); move the board toward the edges and corners"));
  }
}

double heldout_rms_px(const DetectedViews& views, int coefficients, int folds) {
  const size_t n = views.detections.size();
  const size_t k = std::min<size_t>(static_cast<size_t>(std::max(2, folds)), n);
  double sse = 0;
  size_t count = 0;
  for (size_t fold = 0; fold < k; ++fold) {
    std::vector<size_t> train, test;
    for (size_t i = 0; i < n; ++i) (i % k == fold ? test : train).push_back(i);
    const CvSolution s =
        cv_calibrate(cv_views(views.detections, train), views.image_size, coefficients);
    const CvViews held = cv_views(views.detections, test);
    for (size_t v = 0; v < held.object.size(); ++v) {
      cv::Mat rvec, tvec;
      cv::solvePnP(held.object[v], held.pixels[v], s.k_matrix, s.distortion, rvec, tvec);
      cv::solvePnPRefineLM(held.object[v], held.pixels[v], s.k_matrix, s.distortion, rvec, tvec);
      std::vector<cv::Point2f> projected;
      cv::projectPoints(held.object[v], rvec, tvec, s.k_matrix, s.distortion, projected);
      for (size_t i = 0; i < projected.size(); ++i) {
        const cv::Point2f d = projected[i] - held.pixels[v][i];
        sse += d.dot(d);
        ++count;
      }
    }
  }
  return std::sqrt(sse / static_cast<double>(std::max<size_t>(1, count)));
}

namespace {

std::vector<BundleView> bundle_views(const DetectedViews& views, const CvSolution& start) {
  std::vector<BundleView> out;
  for (size_t v = 0; v < views.detections.size(); ++v) {
    BundleView b;
    b.pixels = views.detections[v].pixels;
    b.object_mm = views.detections[v].object_mm;
    for (int i = 0; i < 3; ++i) {
      b.pose.angle_axis[i] = start.rvecs[v].at<double>(i);
      b.pose.translation_mm[i] = start.tvecs[v].at<double>(i);
    }
    out.push_back(std::move(b));
  }
  return out;
}

std::vector<ViewReport> view_reports(const DetectedViews& views, const IntrinsicsVector& intrinsics,
                                     const std::vector<BundleView>& solved) {
  const rig::PinholeCamera<double> camera = pinhole_from_intrinsics(intrinsics);
  std::vector<ViewReport> out;
  for (size_t v = 0; v < solved.size(); ++v) {
    ViewReport r;
    r.name = views.names[v];
    r.pose = solved[v].pose;
    r.corners = static_cast<int>(solved[v].pixels.size());
    double sse = 0;
    for (size_t i = 0; i < solved[v].pixels.size(); ++i) {
      Vector2d p;
      const double e = project_board_point(camera, r.pose, solved[v].object_mm[i], &p)
                           ? (p - solved[v].pixels[i]).norm()
                           : std::numeric_limits<double>::infinity();
      sse += e * e;
      r.worst_px = std::max(r.worst_px, e);
    }
    r.rms_px = std::sqrt(sse / std::max(1, r.corners));
    out.push_back(r);
  }
  return out;
}

// Indices of views whose RMS exceeds factor x the median and the floor.
std::vector<size_t> outlier_views(const std::vector<ViewReport>& reports,
                                  const IntrinsicsOptions& o) {
  std::vector<double> rms;
  for (const ViewReport& r : reports) rms.push_back(r.rms_px);
  const double typical = median(rms);
  std::vector<size_t> out;
  for (size_t v = 0; v < reports.size(); ++v) {
    if (reports[v].rms_px > o.outlier_view_factor * typical &&
        reports[v].rms_px > o.outlier_view_floor_px)
      out.push_back(v);
  }
  return out;
}

}  // namespace

IntrinsicsResult calibrate_detected(const DetectedViews& input, int coefficients,
                                    const IntrinsicsOptions& options, bool reject_outliers,
                                    const std::vector<NamedImage>* images_for_refinement) {
  DetectedViews views = input;
  IntrinsicsResult result;
  result.rejected = views.rejected;
  std::vector<BundleView> solved;
  BundleResult bundle;
  for (int pass = 0;; ++pass) {
    const CvSolution start =
        cv_calibrate(cv_views(views.detections, all_indices(views.detections.size())),
                     views.image_size, coefficients);
    solved = bundle_views(views, start);
    bundle = refine_camera(intrinsics_from_cv(start.k_matrix, start.distortion, coefficients),
                           &solved, 0.0);
    result.views = view_reports(views, bundle.intrinsics, solved);
    const std::vector<size_t> outliers =
        reject_outliers ? outlier_views(result.views, options) : std::vector<size_t>{};
    if (outliers.empty() || pass >= 2) break;
    for (auto it = outliers.rbegin(); it != outliers.rend(); ++it) {
      result.rejected.push_back(
          {views.names[*it],
           "outliers: reprojection RMS " + fixed_text(result.views[*it].rms_px, 3) + " px"});
      views.names.erase(views.names.begin() + static_cast<long>(*it));
      views.detections.erase(views.detections.begin() + static_cast<long>(*it));
    }
    check_view_set(views, options);
  }
  if (images_for_refinement != nullptr && options.second_refinement) {
    // Second pass: corners refined again from the first solve's projections, then solved.
    const rig::PinholeCamera<double> camera = pinhole_from_intrinsics(bundle.intrinsics);
    for (size_t v = 0; v < views.detections.size(); ++v) {
      const auto named =
          std::find_if(images_for_refinement->begin(), images_for_refinement->end(),
                       [&](const NamedImage& n) { return n.name == views.names[v]; });
      if (named == images_for_refinement->end()) continue;
      std::vector<Vector2d> predicted;
      for (size_t i = 0; i < solved[v].object_mm.size(); ++i) {
        Vector2d p = solved[v].pixels[i];
        project_board_point(camera, solved[v].pose, solved[v].object_mm[i], &p);
        predicted.push_back(p);
      }
      refine_corners_from_prediction(named->image, predicted, options.detection, 1.0,
                                     &views.detections[v]);
      solved[v].pixels = views.detections[v].pixels;
    }
    bundle = refine_camera(bundle.intrinsics, &solved, 0.0);
    result.views = view_reports(views, bundle.intrinsics, solved);
  }
  result.intrinsics = bundle.intrinsics;
  result.covariance = bundle.intrinsics_covariance;
  result.rms_px = bundle.rms_px;
  result.residual_sigma_px = std::sqrt(bundle.residual_variance_px2);
  for (const auto& d : views.detections) result.corners += static_cast<int>(d.pixels.size());
  rig::Camera& camera = result.camera;
  camera.width_px = views.image_size.width;
  camera.height_px = views.image_size.height;
  camera.k_matrix << bundle.intrinsics[0], 0, bundle.intrinsics[2], 0, bundle.intrinsics[1],
      bundle.intrinsics[3], 0, 0, 1;
  camera.distortion.assign(bundle.intrinsics.begin() + 4, bundle.intrinsics.end());
  return result;
}

IntrinsicsResult calibrate_intrinsics(const std::vector<NamedImage>& images, const BoardSpec& spec,
                                      const IntrinsicsOptions& options) {
  const DetectedViews views = detect_views(images, spec, options.detection);
  check_view_set(views, options);
  std::vector<ModelScore> scores;
  std::vector<int> candidates;
  if (options.model != DistortionModel::kEight) candidates.push_back(5);
  if (options.model != DistortionModel::kFive) candidates.push_back(8);
  for (int coefficients : candidates) {
    ModelScore score;
    score.coefficients = coefficients;
    score.heldout_rms_px = candidates.size() > 1
                               ? heldout_rms_px(views, coefficients, options.folds)
                               : std::numeric_limits<double>::quiet_NaN();
    scores.push_back(score);
  }
  int chosen = candidates.front();
  if (scores.size() == 2 &&
      scores[1].heldout_rms_px < (1.0 - options.richer_model_gain) * scores[0].heldout_rms_px) {
    chosen = 8;
  }
  IntrinsicsResult result = calibrate_detected(views, chosen, options, true, &images);
  for (ModelScore& score : scores) {
    score.training_rms_px =
        score.coefficients == chosen
            ? result.rms_px
            : calibrate_detected(views, score.coefficients, options, true, nullptr).rms_px;
  }
  result.model_scores = scores;
  return result;
}

}  // namespace facetlab::calib
