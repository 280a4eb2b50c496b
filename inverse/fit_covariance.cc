#include "inverse/fit_covariance.h"

#include <ceres/covariance.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <utility>

namespace facetlab::inverse {
namespace {

using BlockPair = std::pair<const double*, const double*>;

template <int R, int C>
Eigen::Matrix<double, R, C> block_of(const ceres::Covariance& covariance, const double* a,
                                     const double* b) {
  Eigen::Matrix<double, R, C, Eigen::RowMajor> m;
  covariance.GetCovarianceBlock(a, b, m.data());
  return m;
}

}  // namespace

double FitCovariance::normal_tangent_sigma_rad(std::size_t facet) const {
  if (!valid || facet >= normal.size()) return INFINITY;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(normal[facet]);
  return std::sqrt(std::max(0.0, solver.eigenvalues().maxCoeff()));
}

double FitCovariance::distance_sigma_mm(std::size_t facet) const {
  if (!valid || facet >= distance.size()) return INFINITY;
  return std::sqrt(std::max(0.0, distance[facet]));
}

FitCovariance compute_fit_covariance(ceres::Problem* problem, const std::vector<double*>& normals,
                                     const std::vector<double*>& distances,
                                     const std::vector<double*>& seat_rotations,
                                     const std::vector<double*>& seat_offsets,
                                     const std::vector<double*>& laser_tilts) {
  FitCovariance result;
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;  // drop directions with no information instead of failing
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<BlockPair> pairs;
  const double* rotation0 = seat_rotations.empty() ? nullptr : seat_rotations.front();
  const double* offset0 = seat_offsets.empty() ? nullptr : seat_offsets.front();
  for (std::size_t i = 0; i < normals.size(); ++i) {
    pairs.emplace_back(normals[i], normals[i]);
    pairs.emplace_back(distances[i], distances[i]);
    if (rotation0) pairs.emplace_back(normals[i], rotation0);
    if (offset0) pairs.emplace_back(distances[i], offset0);
  }
  for (std::size_t p = 0; p < seat_rotations.size(); ++p) {
    pairs.emplace_back(seat_rotations[p], seat_rotations[p]);
    pairs.emplace_back(seat_offsets[p], seat_offsets[p]);
  }
  for (const double* tilt : laser_tilts) pairs.emplace_back(tilt, tilt);
  if (!covariance.Compute(pairs, problem)) return result;
  result.valid = true;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    result.normal.push_back(block_of<3, 3>(covariance, normals[i], normals[i]));
    result.distance.push_back(block_of<1, 1>(covariance, distances[i], distances[i])(0, 0));
    result.normal_seat_rotation.push_back(
        rotation0 ? block_of<3, 3>(covariance, normals[i], rotation0) : Eigen::Matrix3d::Zero());
    result.distance_seat_offset.push_back(
        offset0 ? Eigen::RowVector3d(block_of<1, 3>(covariance, distances[i], offset0))
                : Eigen::RowVector3d::Zero());
  }
  for (std::size_t p = 0; p < seat_rotations.size(); ++p) {
    result.seat_rotation.push_back(
        block_of<3, 3>(covariance, seat_rotations[p], seat_rotations[p]));
    result.seat_offset.push_back(block_of<3, 3>(covariance, seat_offsets[p], seat_offsets[p]));
  }
  for (const double* tilt : laser_tilts)
    result.laser_tilt.push_back(block_of<2, 2>(covariance, tilt, tilt));
  return result;
}

}  // namespace facetlab::inverse
