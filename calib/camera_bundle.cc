#include "calib/camera_bundle.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace facetlab::calib {
namespace {

// A corner's reprojection error, templated on the intrinsics' coefficient count.
template <int kCoefficients>
struct CornerResidual {
  CornerResidual(const Eigen::Vector2d& pixel, const Eigen::Vector3d& point)
      : pixel_(pixel), point_(point) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* angle_axis, const T* translation,
                  T* residual) const {
    const T point[3] = {T(point_.x()), T(point_.y()), T(point_.z())};
    T in_camera[3];
    ceres::AngleAxisRotatePoint(angle_axis, point, in_camera);
    for (int i = 0; i < 3; ++i) in_camera[i] += translation[i];
    const rig::PinholeCamera<T> camera = pinhole_from_values(intrinsics, 4 + kCoefficients);
    const Vec2<T> xy(in_camera[0] / in_camera[2], in_camera[1] / in_camera[2]);
    const Vec2<T> projected = rig::pixel_from_normalised(camera, xy);
    residual[0] = projected.x() - pixel_.x();
    residual[1] = projected.y() - pixel_.y();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& pixel, const Eigen::Vector3d& point) {
    return new ceres::AutoDiffCostFunction<CornerResidual, 2, 4 + kCoefficients, 3, 3>(
        new CornerResidual(pixel, point));
  }

  Eigen::Vector2d pixel_;
  Eigen::Vector3d point_;
};

ceres::CostFunction* corner_cost(int coefficients, const Eigen::Vector2d& pixel,
                                 const Eigen::Vector3d& point) {
  switch (coefficients) {
    case 4:
      return CornerResidual<4>::Create(pixel, point);
    case 5:
      return CornerResidual<5>::Create(pixel, point);
    case 8:
      return CornerResidual<8>::Create(pixel, point);
    default:
      return CornerResidual<12>::Create(pixel, point);
  }
}

}  // namespace

rig::PinholeCamera<double> pinhole_from_intrinsics(const IntrinsicsVector& intrinsics) {
  return pinhole_from_values(intrinsics.data(), static_cast<int>(intrinsics.size()));
}

BundleResult refine_camera(const IntrinsicsVector& start, std::vector<BundleView>* views,
                           double huber_px) {
  BundleResult result;
  result.intrinsics = start;
  const int coefficients = static_cast<int>(start.size()) - 4;
  ceres::Problem problem;
  int corners = 0;
  for (BundleView& view : *views) {
    for (size_t i = 0; i < view.pixels.size(); ++i) {
      problem.AddResidualBlock(corner_cost(coefficients, view.pixels[i], view.object_mm[i]),
                               huber_px > 0 ? new ceres::HuberLoss(huber_px) : nullptr,
                               result.intrinsics.data(), view.pose.angle_axis.data(),
                               view.pose.translation_mm.data());
      ++corners;
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.converged = summary.IsSolutionUsable();
  const double ssr = 2.0 * summary.final_cost;
  const int parameters = static_cast<int>(start.size()) + 6 * static_cast<int>(views->size());
  result.rms_px = std::sqrt(ssr / std::max(1, corners));
  result.residual_variance_px2 = ssr / std::max(1, 2 * corners - parameters);

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;  // a degenerate set shows as huge variances
  ceres::Covariance covariance(covariance_options);
  const std::vector<const double*> blocks = {result.intrinsics.data()};
  if (covariance.Compute(blocks, &problem)) {
    const int n = static_cast<int>(start.size());
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
    covariance.GetCovarianceMatrix(blocks, c.data());
    result.intrinsics_covariance = c * result.residual_variance_px2;
  }
  return result;
}

bool project_board_point(const rig::PinholeCamera<double>& camera, const BoardPose& pose,
                         const Eigen::Vector3d& point_mm, Eigen::Vector2d* pixel) {
  Eigen::Vector3d in_camera;
  ceres::AngleAxisRotatePoint(pose.angle_axis.data(), point_mm.data(), in_camera.data());
  in_camera += pose.translation_mm;
  return rig::project_to_pixel(camera, in_camera, pixel);
}

Eigen::MatrixXd pixel_jacobian_wrt_intrinsics(const IntrinsicsVector& intrinsics,
                                              const Eigen::Vector2d& normalised_xy) {
  using Jet = ceres::Jet<double, 4 + rig::kDistortionSlots>;
  const int n = static_cast<int>(intrinsics.size());
  std::vector<Jet> values(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    values[static_cast<size_t>(i)] = Jet(intrinsics[static_cast<size_t>(i)], i);
  const rig::PinholeCamera<Jet> camera = pinhole_from_values(values.data(), n);
  const Vec2<Jet> pixel =
      rig::pixel_from_normalised(camera, Vec2<Jet>(Jet(normalised_xy.x()), Jet(normalised_xy.y())));
  Eigen::MatrixXd jacobian(2, n);
  for (int i = 0; i < n; ++i) {
    jacobian(0, i) = pixel.x().v[i];
    jacobian(1, i) = pixel.y().v[i];
  }
  return jacobian;
}

}  // namespace facetlab::calib
