#pragma once

// The camera's least-squares problem over all views (Ceres): intrinsics (fx, fy, cx, cy
// and N distortion coefficients, OpenCV order) and one board pose per view, minimising
// the corner reprojection errors; and the covariance of the intrinsics from the inverse
// of J^T J scaled by the residual variance (the same estimate as OpenCV's
// stdDeviationsIntrinsics, here with the correlations kept for propagation).

#include <Eigen/Core>
#include <vector>

#include "rig/camera_model.h"

namespace facetlab::calib {

struct BoardPose {
  Eigen::Vector3d angle_axis = Eigen::Vector3d::Zero();  // camera_from_board rotation
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
};

struct BundleView {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> object_mm;
  BoardPose pose;  // start value in, solution out
};

// [fx, fy, cx, cy, k1, k2, p1, p2, k3, (k4, k5, k6)]: 4 + the model's coefficient count.
using IntrinsicsVector = std::vector<double>;

struct BundleResult {
  IntrinsicsVector intrinsics;
  Eigen::MatrixXd intrinsics_covariance;  // of the vector above; empty if singular
  double residual_variance_px2 = 0.0;     // per coordinate, SSR / (2 N - parameters)
  double rms_px = 0.0;                    // sqrt(SSR / N): per corner, as OpenCV reports it
  bool converged = false;
};

// The camera of [fx, fy, cx, cy, coefficients...] (any scalar; missing slots zero).
template <typename T>
rig::PinholeCamera<T> pinhole_from_values(const T* values, int count) {
  rig::PinholeCamera<T> camera;
  camera.fx = values[0];
  camera.fy = values[1];
  camera.cx = values[2];
  camera.cy = values[3];
  for (int i = 0; i < rig::kDistortionSlots; ++i) camera.distortion[i] = T(0.0);
  for (int i = 4; i < count && i < 4 + rig::kDistortionSlots; ++i)
    camera.distortion[i - 4] = values[i];
  return camera;
}

rig::PinholeCamera<double> pinhole_from_intrinsics(const IntrinsicsVector& intrinsics);

// Solves in place (the views' poses are updated). huber_px > 0 puts a Huber loss of that
// scale on each corner; 0 is plain least squares.
BundleResult refine_camera(const IntrinsicsVector& start, std::vector<BundleView>* views,
                           double huber_px);

// The projection of a board point under a pose (false behind the camera).
bool project_board_point(const rig::PinholeCamera<double>& camera, const BoardPose& pose,
                         const Eigen::Vector3d& point_mm, Eigen::Vector2d* pixel);

// d pixel / d intrinsics for a fixed ray (normalised undistorted xy), 2 x (4 + N): how
// the intrinsics' covariance reaches an image position.
Eigen::MatrixXd pixel_jacobian_wrt_intrinsics(const IntrinsicsVector& intrinsics,
                                              const Eigen::Vector2d& normalised_xy);

}  // namespace facetlab::calib
