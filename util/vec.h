#pragma once

// Fixed-size Eigen vectors templated on the scalar, so that one geometry serves double in
// the tracer and ceres::Jet in the fit.

#include <Eigen/Core>

namespace facetlab {

template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

}  // namespace facetlab
