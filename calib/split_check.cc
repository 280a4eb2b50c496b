#include "calib/split_check.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <map>

#include "calib/number_text.h"
#include "util/math.h"

namespace facetlab::calib {
namespace {

using Eigen::Vector2d;

DetectedViews subset(const DetectedViews& views, int parity) {
  DetectedViews out;
  out.image_size = views.image_size;
  for (size_t v = 0; v < views.detections.size(); ++v) {
    if (static_cast<int>(v % 2) != parity) continue;
    out.names.push_back(views.names[v]);
    out.detections.push_back(views.detections[v]);
  }
  return out;
}

double projected_sigma_px(const IntrinsicsResult& r, const Vector2d& xy) {
  if (r.covariance.rows() != static_cast<int>(r.intrinsics.size())) {
    return std::numeric_limits<double>::infinity();
  }
  const Eigen::MatrixXd j = pixel_jacobian_wrt_intrinsics(r.intrinsics, xy);
  return std::sqrt((j * r.covariance * j.transpose()).trace());
}

// Residual coordinates of every corner in the full solve.
std::vector<Vector2d> corner_residuals(const DetectedViews& views, const IntrinsicsResult& r) {
  const rig::PinholeCamera<double> camera = pinhole_from_intrinsics(r.intrinsics);
  std::vector<Vector2d> out;
  for (size_t v = 0; v < r.views.size(); ++v) {
    const BoardDetection& d = views.detections[v];
    for (size_t i = 0; i < d.pixels.size(); ++i) {
      Vector2d p;
      if (project_board_point(camera, r.views[v].pose, d.object_mm[i], &p))
        out.push_back(p - d.pixels[i]);
    }
  }
  return out;
}

}  // namespace

double corner_noise_px(const std::vector<BoardDetection>& detections, double square_mm) {
  double sse = 0, dof = 0;
  for (const BoardDetection& d : detections) {
    std::map<std::pair<long, long>, size_t> at;
    for (size_t i = 0; i < d.object_mm.size(); ++i) {
      at[{std::lround(d.object_mm[i].x() / square_mm),
          std::lround(d.object_mm[i].y() / square_mm)}] = i;
    }
    for (const auto& [key, centre] : at) {
      std::vector<size_t> near;
      for (long dj = -2; dj <= 2; ++dj) {
        for (long di = -2; di <= 2; ++di) {
          const auto it = at.find({key.first + di, key.second + dj});
          if (it != at.end()) near.push_back(it->second);
        }
      }
      if (near.size() < 20) continue;
      Eigen::MatrixXd a(near.size(), 6);
      Eigen::MatrixXd b(near.size(), 2);
      for (size_t k = 0; k < near.size(); ++k) {
        const double x = d.object_mm[near[k]].x() / square_mm - key.first;
        const double y = d.object_mm[near[k]].y() / square_mm - key.second;
        a.row(static_cast<long>(k)) << 1, x, y, x * x, x * y, y * y;
        b.row(static_cast<long>(k)) = d.pixels[near[k]].transpose();
      }
      const Eigen::MatrixXd coefficients = a.colPivHouseholderQr().solve(b);
      sse += (a * coefficients - b).squaredNorm();
      dof += 2.0 * (static_cast<double>(near.size()) - 6.0);
    }
  }
  return dof > 0 ? std::sqrt(sse / dof) : std::numeric_limits<double>::quiet_NaN();
}

CheckResult check_calibration(const std::vector<NamedImage>& images, const BoardSpec& spec,
                              const CheckOptions& options) {
  CheckResult out;
  const DetectedViews views = detect_views(images, spec, options.intrinsics.detection);
  check_view_set(views, options.intrinsics);
  IntrinsicsOptions half_options = options.intrinsics;
  half_options.min_views = std::max(3, options.intrinsics.min_views / 2);
  int coefficients = options.intrinsics.model == DistortionModel::kEight ? 8 : 5;
  if (options.intrinsics.model == DistortionModel::kAuto) {
    const double five = heldout_rms_px(views, 5, options.intrinsics.folds);
    const double eight = heldout_rms_px(views, 8, options.intrinsics.folds);
    if (eight < (1.0 - options.intrinsics.richer_model_gain) * five) coefficients = 8;
  }
  out.coefficients = coefficients;
  // Every view kept: the check judges the data as given.
  out.full = calibrate_detected(views, coefficients, options.intrinsics, false, nullptr);
  const DetectedViews a = subset(views, 0);
  const DetectedViews b = subset(views, 1);
  check_view_set(a, half_options);
  check_view_set(b, half_options);
  out.half_a = calibrate_detected(a, coefficients, half_options, false, nullptr);
  out.half_b = calibrate_detected(b, coefficients, half_options, false, nullptr);

  // Agreement over the corners' bounding box.
  Eigen::AlignedBox2d box;
  for (const BoardDetection& d : views.detections) {
    for (const Vector2d& p : d.pixels) box.extend(p);
  }
  const rig::PinholeCamera<double> camera_a = pinhole_from_intrinsics(out.half_a.intrinsics);
  const rig::PinholeCamera<double> camera_b = pinhole_from_intrinsics(out.half_b.intrinsics);
  const int g = std::max(2, options.grid);
  for (int j = 0; j < g; ++j) {
    for (int i = 0; i < g; ++i) {
      const Vector2d pixel =
          box.min() + (box.max() - box.min()).cwiseProduct(Vector2d(i, j) / (g - 1));
      Vector2d xy;
      if (!rig::normalised_from_pixel(camera_a, pixel, &xy)) continue;
      const Vector2d in_b = rig::pixel_from_normalised(camera_b, xy);
      const double difference = (in_b - pixel).norm();
      const double sigma_sum =
          projected_sigma_px(out.half_a, xy) + projected_sigma_px(out.half_b, xy);
      out.grid_pixels.push_back(pixel);
      out.grid_difference_px.push_back(difference);
      out.grid_sigma_sum_px.push_back(sigma_sum);
      const double ratio = difference / sigma_sum;
      out.max_difference_px = std::max(out.max_difference_px, difference);
      if (!(ratio <= out.max_agreement_ratio)) {
        out.max_agreement_ratio = ratio;
        out.worst_pixel = pixel;
      }
    }
  }
  out.agreement_pass = out.max_agreement_ratio <= options.agreement_limit;
  if (!out.agreement_pass) {
    out.failures.push_back(
        "the halves disagree by " + fixed_text(out.max_agreement_ratio, 2) +
        "x the sum of their sigmas at pixel (" + fixed_text(out.worst_pixel.x(), 0) + ", " +
        fixed_text(out.worst_pixel.y(), 0) + "), limit " + fixed_text(options.agreement_limit, 2));
  }

  // Outliers in the full solve.
  const std::vector<Vector2d> residuals = corner_residuals(views, out.full);
  std::vector<double> magnitudes;
  for (const Vector2d& r : residuals) {
    magnitudes.push_back(std::abs(r.x()));
    magnitudes.push_back(std::abs(r.y()));
  }
  const double robust_sigma = 1.4826 * median(magnitudes);
  int outliers = 0;
  for (const Vector2d& r : residuals)
    outliers += r.norm() > options.outlier_sigmas * robust_sigma ? 1 : 0;
  out.outlier_fraction =
      static_cast<double>(outliers) / static_cast<double>(std::max<size_t>(1, residuals.size()));
  out.outliers_pass = out.outlier_fraction < options.outlier_limit;
  if (!out.outliers_pass) {
    out.failures.push_back(fixed_text(100 * out.outlier_fraction, 1) +
                           " % of the corners are outliers (beyond " +
                           fixed_text(options.outlier_sigmas, 1) + " robust sigmas), limit " +
                           fixed_text(100 * options.outlier_limit, 1) + " %");
  }

  // Residuals against the model-free corner noise.
  out.residual_sigma_px = out.full.residual_sigma_px;
  out.corner_noise_px = corner_noise_px(views.detections, spec.square_mm);
  out.noise_pass = std::isfinite(out.corner_noise_px) &&
                   out.residual_sigma_px <= options.noise_ratio_limit * out.corner_noise_px;
  if (!out.noise_pass) {
    out.failures.push_back("the reprojection residuals (sigma " +
                           fixed_text(out.residual_sigma_px, 3) + " px) exceed the corner noise (" +
                           fixed_text(out.corner_noise_px, 3) + " px) by more than " +
                           fixed_text(options.noise_ratio_limit, 2) +
                           "x: a lens model that does not fit, or bad views");
  }
  out.pass = out.agreement_pass && out.outliers_pass && out.noise_pass;
  return out;
}

}  // namespace facetlab::calib
