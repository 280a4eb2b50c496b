#include "inverse/vote_support.h"

namespace facetlab::inverse {

std::vector<double> vote_support(const std::vector<Eigen::Vector2d>& displacement_px,
                                 const std::vector<double>& weight, double tolerance_px) {
  const double tolerance2 = tolerance_px * tolerance_px;
  const std::size_t n = displacement_px.size();
  std::vector<double> x(n), y(n), support(n, 0.0);
  for (std::size_t a = 0; a < n; ++a) x[a] = displacement_px[a].x(), y[a] = displacement_px[a].y();
  // Vote b is added to every support at once, b in index order: each support sums the same
  // weights in the same order as a test of every b against one a would, while the inner
  // loop runs over independent supports without a branch, which the compiler vectorises.
  for (std::size_t b = 0; b < n; ++b) {
    const double xb = x[b], yb = y[b], wb = weight[b];
    for (std::size_t a = 0; a < n; ++a) {
      const double dx = x[a] - xb, dy = y[a] - yb;
      support[a] += dx * dx + dy * dy <= tolerance2 ? wb : 0.0;
    }
  }
  return support;
}

}  // namespace facetlab::inverse
