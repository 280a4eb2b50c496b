#pragma once

// OpenCV's pinhole camera with lens distortion, written once as templates on the scalar T
// so that the same code runs with double and with ceres::Jet (the fit differentiates it).
// The formulas and their order of operations follow cv::projectPoints
// (modules/calib3d/src/calibration.cpp, cvProjectPoints2Internal, OpenCV 4.6) so the two
// agree to rounding. The only branches on T values are physical ones: a point behind the
// camera, and the convergence tests of the Newton inversion.
//
// Frames: camera frame as OpenCV (x right, y down, z forward, mm); normalised image
// coordinates (x/z, y/z); pixels with the centre of the top-left pixel at (0, 0).

#include <ceres/jet_fwd.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "util/vec.h"

namespace facetlab::rig {

// The value of a scalar without its derivatives, for decisions (which branch of the lens
// is physical) that must not depend on how the value is differentiated.
inline double scalar_part(double x) {
  return x;
}
template <typename T, int N>
double scalar_part(const ceres::Jet<T, N>& x) {
  return scalar_part(x.a);
}

// Distortion slots in OpenCV order: k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4. OpenCV's 4-, 5-,
// 8- and 12-coefficient models are this with the missing slots zero. (The 14-coefficient
// tilted-sensor model is not supported.)
inline constexpr int kDistortionSlots = 12;

// Whether OpenCV accepts this many distortion coefficients and we model them.
inline bool supported_distortion_count(std::size_t count) {
  return count == 0 || count == 4 || count == 5 || count == 8 || count == 12;
}

// The intrinsics: focal lengths and principal point in pixels (OpenCV's K without skew,
// which cv::projectPoints ignores), and the distortion slots.
template <typename T>
struct PinholeCamera {
  T fx = T(1);
  T fy = T(1);
  T cx = T(0);
  T cy = T(0);
  std::array<T, kDistortionSlots> distortion{};

  template <typename U>
  PinholeCamera<U> cast() const {
    PinholeCamera<U> out;
    out.fx = U(fx);
    out.fy = U(fy);
    out.cx = U(cx);
    out.cy = U(cy);
    for (int i = 0; i < kDistortionSlots; ++i) out.distortion[i] = U(distortion[i]);
    return out;
  }
};

// From a K matrix (fx = K(0,0), fy = K(1,1), cx = K(0,2), cy = K(1,2)) and OpenCV's
// distortion vector; coefficients past the 12th are ignored (validation rejects them).
inline PinholeCamera<double> pinhole_camera(const Eigen::Matrix3d& k_matrix,
                                            const std::vector<double>& distortion) {
  PinholeCamera<double> camera;
  camera.fx = k_matrix(0, 0);
  camera.fy = k_matrix(1, 1);
  camera.cx = k_matrix(0, 2);
  camera.cy = k_matrix(1, 2);
  for (std::size_t i = 0; i < distortion.size() && i < std::size_t{kDistortionSlots}; ++i) {
    camera.distortion[i] = distortion[i];
  }
  return camera;
}

// Normalised undistorted (x, y) -> normalised distorted (xd, yd), as OpenCV:
//   xd = x R + 2 p1 x y + p2 (r2 + 2 x^2) + s1 r2 + s2 r2^2
//   yd = y R + p1 (r2 + 2 y^2) + 2 p2 x y + s3 r2 + s4 r2^2
// with R = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3).
template <typename T>
Vec2<T> distort_normalised(const std::array<T, kDistortionSlots>& k, const Vec2<T>& xy) {
  const T& x = xy.x();
  const T& y = xy.y();
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T r6 = r4 * r2;
  const T a1 = 2.0 * x * y;
  const T a2 = r2 + 2.0 * x * x;
  const T a3 = r2 + 2.0 * y * y;
  const T cdist = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r6;
  const T icdist2 = 1.0 / (1.0 + k[5] * r2 + k[6] * r4 + k[7] * r6);
  return Vec2<T>(x * cdist * icdist2 + k[2] * a1 + k[3] * a2 + k[8] * r2 + k[9] * r4,
                 y * cdist * icdist2 + k[2] * a3 + k[3] * a1 + k[10] * r2 + k[11] * r4);
}

// d/dr of the radial map r -> r R(r^2) at r^2 = r2: R + 2 r2 dR/d(r2).
inline double radial_slope(const std::array<double, kDistortionSlots>& k, double r2) {
  const double r4 = r2 * r2;
  const double numerator = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r4 * r2;
  const double denominator = 1.0 + k[5] * r2 + k[6] * r4 + k[7] * r4 * r2;
  const double d_numerator = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4;
  const double d_denominator = k[5] + 2.0 * k[6] * r2 + 3.0 * k[7] * r4;
  return (numerator * denominator +
          2.0 * r2 * (d_numerator * denominator - numerator * d_denominator)) /
         (denominator * denominator);
}

// Number of radii at which inside_lens_fold samples the radial slope.
inline constexpr int kFoldSamples = 32;

// Whether the radial slope is positive at every normalised radius^2 in [0, r2_max]: the
// slope's numerator and denominator, polynomials in r^2, are checked on a grid, each
// above the most it can change within half a grid step there. False means a fold, a pole,
// or bounds too loose to prove it (a slope within ~1e-3 of zero). camera_model.cc.
bool radial_slope_proven_positive(const std::array<double, kDistortionSlots>& k, double r2_max);

// Whether radius2 is within a range already proven (radial_slope_proven_positive) free of
// folds for this lens, proving one up to twice radius2 when it is not. Remembers the
// last few lenses per thread, so a fit projecting many points with one camera checks each
// with a comparison instead of kFoldSamples slope evaluations. camera_model.cc.
bool within_proven_unfolded(const std::array<double, kDistortionSlots>& k, double radius2);

// Whether a normalised radius^2 lies on the lens's physical branch: the radial map
// r -> r R(r^2) still increasing at kFoldSamples radii evenly spaced up to r (and at r).
// Past the first fold the model sends rays back over the image (a real lens does not
// image them there), so neither projection nor inversion may use that branch. A fold
// narrower than r / kFoldSamples between samples could go unseen; real lens fits have
// none.
template <typename T>
bool inside_lens_fold(const std::array<T, kDistortionSlots>& distortion, const T& radius2) {
  const double r2 = scalar_part(radius2);
  if (!(r2 >= 0.0)) return false;  // not a number
  std::array<double, kDistortionSlots> k;
  for (int i = 0; i < kDistortionSlots; ++i) k[i] = scalar_part(distortion[i]);
  if (within_proven_unfolded(k, r2)) return true;  // then every sample below is positive
  const double r = std::sqrt(r2);
  for (int sample = 1; sample <= kFoldSamples; ++sample) {
    const double radius = r * sample / kFoldSamples;
    if (!(radial_slope(k, radius * radius) > 0.0)) return false;
  }
  return true;
}

// d(xd, yd) / d(x, y) of distort_normalised, derived term by term from the formula above
// (tests check it against automatic differentiation).
template <typename T>
Eigen::Matrix<T, 2, 2> distortion_jacobian(const std::array<T, kDistortionSlots>& k,
                                           const Vec2<T>& xy) {
  const T& x = xy.x();
  const T& y = xy.y();
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T numerator = 1.0 + k[0] * r2 + k[1] * r4 + k[4] * r4 * r2;
  const T denominator = 1.0 + k[5] * r2 + k[6] * r4 + k[7] * r4 * r2;
  const T d_numerator = k[0] + 2.0 * k[1] * r2 + 3.0 * k[4] * r4;  // d/d(r2)
  const T d_denominator = k[5] + 2.0 * k[6] * r2 + 3.0 * k[7] * r4;
  const T radial = numerator / denominator;
  const T d_radial = (d_numerator * denominator - numerator * d_denominator) /
                     (denominator * denominator);  // dR/d(r2)
  const T prism_x = k[8] + 2.0 * k[9] * r2;        // d(s1 r2 + s2 r2^2)/d(r2)
  const T prism_y = k[10] + 2.0 * k[11] * r2;
  Eigen::Matrix<T, 2, 2> jacobian;
  jacobian(0, 0) =
      radial + 2.0 * x * x * d_radial + 2.0 * k[2] * y + 6.0 * k[3] * x + 2.0 * x * prism_x;
  jacobian(0, 1) = 2.0 * x * y * d_radial + 2.0 * k[2] * x + 2.0 * k[3] * y + 2.0 * y * prism_x;
  jacobian(1, 0) = 2.0 * x * y * d_radial + 2.0 * k[2] * x + 2.0 * k[3] * y + 2.0 * x * prism_y;
  jacobian(1, 1) =
      radial + 2.0 * y * y * d_radial + 6.0 * k[2] * y + 2.0 * k[3] * x + 2.0 * y * prism_y;
  return jacobian;
}

// Normalised undistorted coordinates -> pixel.
template <typename T>
Vec2<T> pixel_from_normalised(const PinholeCamera<T>& camera, const Vec2<T>& xy) {
  const Vec2<T> distorted = distort_normalised(camera.distortion, xy);
  return Vec2<T>(distorted.x() * camera.fx + camera.cx, distorted.y() * camera.fy + camera.cy);
}

// A point in the camera frame -> pixel, as cv::projectPoints with rvec = tvec = 0 (which
// multiplies by 1/z rather than dividing). Returns false, leaving *pixel alone, for a
// point not in front of the camera (z <= 0) or past the lens's first fold (see
// inside_lens_fold), both of which OpenCV would project anyway.
template <typename T>
bool project_to_pixel(const PinholeCamera<T>& camera, const Vec3<T>& point_in_camera,
                      Vec2<T>* pixel) {
  if (!(point_in_camera.z() > 0.0)) return false;
  const T inverse_z = 1.0 / point_in_camera.z();
  const Vec2<T> xy(point_in_camera.x() * inverse_z, point_in_camera.y() * inverse_z);
  if (!inside_lens_fold(camera.distortion, T(xy.squaredNorm()))) return false;
  *pixel = pixel_from_normalised(camera, xy);
  return true;
}

// The Newton inversion's limits: distorted-coordinate residual below which it stops
// (relative to 1 + |target|; 1e-12 normalised is 1e-9 px even at f = 1000 px), and the
// iteration and step-halving budgets.
inline constexpr double kUndistortTolerance = 1e-12;
inline constexpr int kUndistortMaxIterations = 60;
inline constexpr int kUndistortMaxHalvings = 30;

// Pixel -> normalised undistorted (x, y): solves distort_normalised(x, y) = ((u - cx)/fx,
// (v - cy)/fy) by Newton's method with step halving (OpenCV's fixed-point iteration in
// cv::undistortPoints stalls for strong distortion). Starts at the distorted coordinates.
//
// Convergence range: Newton converges (quadratically, in 3-6 steps for lenses of a few
// per cent distortion) to the preimage whenever the straight path from the start to the
// preimage stays where the map is a local diffeomorphism (det J > 0). For a radial model
// this is: the preimage radius r is below the first fold r_fold, where d/dr [r R(r^2)]
// first reaches 0 (k1 = -0.5 alone: r_fold = sqrt(2/3), distorted radius <= 0.544), with
// tangential and prism terms small against the radial derivative. Steps that would land
// where det J <= 0 are halved. Beyond the fold a pixel has no preimage on the physical
// branch; then (including a root found past the fold, see inside_lens_fold), or when the
// residual stays above the tolerance, it returns false and leaves *xy alone.
// With T = ceres::Jet the derivatives converge with the value: the last step is taken at
// a residual below the tolerance, so they are the implicit-function derivatives.
template <typename T>
bool normalised_from_pixel(const PinholeCamera<T>& camera, const Vec2<T>& pixel, Vec2<T>* xy) {
  using std::sqrt;
  const Vec2<T> target((pixel.x() - camera.cx) / camera.fx, (pixel.y() - camera.cy) / camera.fy);
  const T scale = 1.0 + sqrt(target.squaredNorm());
  const T tolerance = kUndistortTolerance * scale;
  Vec2<T> estimate = target;
  Vec2<T> residual = distort_normalised(camera.distortion, estimate) - target;
  T residual_norm = sqrt(residual.squaredNorm());
  for (int iteration = 0; iteration < kUndistortMaxIterations; ++iteration) {
    const Eigen::Matrix<T, 2, 2> j = distortion_jacobian(camera.distortion, estimate);
    const T determinant = j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0);
    if (!(determinant > 0.0)) return false;  // a fold: no physical preimage this way
    // Step = J^-1 residual, by Cramer's rule.
    const Vec2<T> step((j(1, 1) * residual.x() - j(0, 1) * residual.y()) / determinant,
                       (j(0, 0) * residual.y() - j(1, 0) * residual.x()) / determinant);
    const bool last_step = residual_norm < tolerance;
    T fraction = T(1.0);
    Vec2<T> trial = estimate - step;
    Vec2<T> trial_residual = distort_normalised(camera.distortion, trial) - target;
    T trial_norm = sqrt(trial_residual.squaredNorm());
    // Halve the step until the residual falls (always, near the root) at a point where
    // the map is still locally invertible.
    auto acceptable = [&] {
      const Eigen::Matrix<T, 2, 2> jt = distortion_jacobian(camera.distortion, trial);
      return trial_norm < residual_norm && jt(0, 0) * jt(1, 1) - jt(0, 1) * jt(1, 0) > 0.0;
    };
    for (int halving = 0; !last_step && !acceptable() && halving < kUndistortMaxHalvings;
         ++halving) {
      fraction = fraction * 0.5;
      trial = estimate - fraction * step;
      trial_residual = distort_normalised(camera.distortion, trial) - target;
      trial_norm = sqrt(trial_residual.squaredNorm());
    }
    if (!last_step && !acceptable()) return false;  // stuck: no descent
    estimate = trial;
    residual = trial_residual;
    residual_norm = trial_norm;
    if (last_step) {
      // One Newton step taken below the tolerance polishes the value to rounding and,
      // for Jets, makes the derivatives those of the exact preimage.
      if (!inside_lens_fold(camera.distortion, T(estimate.squaredNorm()))) return false;
      *xy = estimate;
      return true;
    }
  }
  return false;
}

// Pixel -> ray direction in the camera frame (x, y, 1), not normalised.
template <typename T>
bool camera_ray_from_pixel(const PinholeCamera<T>& camera, const Vec2<T>& pixel,
                           Vec3<T>* ray_in_camera) {
  Vec2<T> xy;
  if (!normalised_from_pixel(camera, pixel, &xy)) return false;
  *ray_in_camera = Vec3<T>(xy.x(), xy.y(), T(1.0));
  return true;
}

}  // namespace facetlab::rig
