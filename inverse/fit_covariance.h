#pragma once

// The covariance of a solved fit (ceres::Covariance, dense SVD: the problems are small and
// the priors keep them full rank), kept as the few blocks the report needs: every facet's
// normal and distance, their cross terms with the first photo's seat pose, and every
// photo's seat pose and laser tilt. Normals are on the sphere: their 3x3 blocks are in the ambient
// space (rank 2, tangent to the sphere).

#include <ceres/problem.h>

#include <Eigen/Core>
#include <vector>

namespace facetlab::inverse {

struct FitCovariance {
  bool valid = false;
  std::vector<Eigen::Matrix3d> normal;                   // per facet
  std::vector<Eigen::Matrix3d> normal_seat_rotation;     // per facet, with photo 0's rotation
  std::vector<double> distance;                          // per facet, mm^2
  std::vector<Eigen::RowVector3d> distance_seat_offset;  // per facet, with photo 0's offset
  std::vector<Eigen::Matrix3d> seat_rotation;            // per photo, rad^2
  std::vector<Eigen::Matrix3d> seat_offset;              // per photo, mm^2
  std::vector<Eigen::Matrix2d> laser_tilt;               // per photo, rad^2 (0: held)

  // The larger standard deviation of the stone-frame normal over the tangent directions.
  double normal_tangent_sigma_rad(std::size_t facet) const;
  double distance_sigma_mm(std::size_t facet) const;
};

// Normals, distances, seat rotations and offsets and laser tilts in the order the fit
// keeps them. Blocks held constant get a zero covariance.
FitCovariance compute_fit_covariance(ceres::Problem* problem, const std::vector<double*>& normals,
                                     const std::vector<double*>& distances,
                                     const std::vector<double*>& seat_rotations,
                                     const std::vector<double*>& seat_offsets,
                                     const std::vector<double*>& laser_tilts);

}  // namespace facetlab::inverse
