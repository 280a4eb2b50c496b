#pragma once

// "Is my calibration good enough?": the views split into two interleaved halves, each
// calibrated alone, and their projections compared over the part of the image the
// corners cover against the uncertainty each half predicts. Three tests must pass:
//   agreement: at every grid pixel |p_A - p_B| <= 1.5 (sigma_A + sigma_B), where p_A, p_B
//     are the pixels the two calibrations give one ray (half A's ray through the grid
//     pixel) and sigma = sqrt(trace(J C J^T)) from each half's intrinsics covariance C;
//   outliers: under 3 % of the corners have a residual beyond 4 robust sigmas (1.4826 MAD
//     of the residual coordinates) in the full set's solve;
//   noise: the full solve's residual sigma is within 1.3x the corner noise, measured
//     without any lens model by fitting each corner's 5 x 5 neighbourhood on the board
//     with a quadratic in the corner's board coordinates.

#include <string>
#include <vector>

#include "calib/intrinsics.h"

namespace facetlab::calib {

struct CheckOptions {
  IntrinsicsOptions intrinsics;
  double agreement_limit = 1.5;    // x (sigma_A + sigma_B)
  double outlier_limit = 0.03;     // fraction of corners
  double outlier_sigmas = 4.0;     // a corner residual beyond this many robust sigmas
  double noise_ratio_limit = 1.3;  // residual sigma / corner noise
  int grid = 15;                   // comparison pixels per side
};

struct CheckResult {
  bool pass = false;
  int coefficients = 0;
  IntrinsicsResult full, half_a, half_b;
  double max_agreement_ratio = 0.0;  // max over the grid of |p_A - p_B| / (sigma_A + sigma_B)
  Eigen::Vector2d worst_pixel = Eigen::Vector2d::Zero();
  double max_difference_px = 0.0;
  std::vector<Eigen::Vector2d> grid_pixels;
  std::vector<double> grid_difference_px, grid_sigma_sum_px;
  double outlier_fraction = 0.0;
  double residual_sigma_px = 0.0;  // full solve, per coordinate
  double corner_noise_px = 0.0;    // per coordinate, from local fits
  bool agreement_pass = false, outliers_pass = false, noise_pass = false;
  std::vector<std::string> failures;  // sentences
};

// Per-coordinate corner noise from local quadratic fits on the board grid (NaN if no
// corner has a full enough neighbourhood).
double corner_noise_px(const std::vector<BoardDetection>& detections, double square_mm);

CheckResult check_calibration(const std::vector<NamedImage>& images, const BoardSpec& spec,
                              const CheckOptions& options);

}  // namespace facetlab::calib
