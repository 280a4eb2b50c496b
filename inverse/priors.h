#pragma once

// The CAD prior (thesis ch. 4.4's "strong prior model"): each parameter block pulled toward
// its CAD or nominal value with the tolerance as one sigma. Small templated functors, as
// Ceres' own examples write them.

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <array>

namespace facetlab::inverse {

// (x - x0) / sigma for a block of N values. For a unit normal on the sphere this is, to
// first order, the tangent deviation in radians over sigma.
template <int N>
struct BlockPrior {
  std::array<double, N> center;
  double sigma;

  template <typename T>
  bool operator()(const T* x, T* residuals) const {
    for (int i = 0; i < N; ++i) residuals[i] = (x[i] - center[i]) / sigma;
    return true;
  }

  static ceres::CostFunction* Create(const std::array<double, N>& center, double sigma) {
    return new ceres::AutoDiffCostFunction<BlockPrior, N, N>(new BlockPrior{center, sigma});
  }
};

}  // namespace facetlab::inverse
