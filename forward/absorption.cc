#include "forward/absorption.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/QR>

#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr const char* kWhat = "elementary beam absorption";

void require_finite(double value, const char* name) {
  if (!std::isfinite(value)) {
    throw InputError(located(kWhat, "", std::string(name) + " is not finite"));
  }
}

void require_beta(double beta_per_mm) {
  if (!std::isfinite(beta_per_mm) || beta_per_mm < 0.0) {
    throw InputError(located(kWhat, "",
                             "absorption coefficient must be finite and >= 0 per mm, got " +
                                 std::to_string(beta_per_mm)));
  }
}

// exp[w0, w1, w2] by its Taylor series about the midpoint m of the nodes:
// exp[z + m] = exp(m) * sum_k h_k(z0, z1, z2) / (k + 2)!, h_k the complete homogeneous
// symmetric polynomial of degree k. Used when the nodes span at most 1, so |z| <= 1/2 and
// h_k / (k+2)! <= (k+1)(k+2)/2 * 2^-k / (k+2)! falls below 1e-17 of the sum by k = 17.
double divided_difference2_taylor(double lo, double mid, double hi) {
  const double m = 0.5 * (lo + hi);
  const double z0 = lo - m, z1 = mid - m, z2 = hi - m;
  // h_k(z0), h_k(z0, z1), h_k(z0, z1, z2) by h_k(S + {z}) = h_k(S) + z h_{k-1}(S + {z}).
  double h0 = 1.0, h01 = 1.0, h012 = 1.0;
  double factorial = 2.0;  // (k + 2)!
  double sum = h012 / factorial;
  for (int k = 1; k <= 30; ++k) {
    h0 *= z0;
    h01 = h0 + z1 * h01;
    h012 = h01 + z2 * h012;
    factorial *= static_cast<double>(k + 2);
    const double term = h012 / factorial;
    sum += term;
    if (std::abs(term) <= 1e-18 * sum) break;
  }
  return std::exp(m) * sum;
}

}  // namespace

double exp_phi1(double z) {
  if (z == 0.0) return 1.0;
  return std::expm1(z) / z;
}

double exp_divided_difference2(double w0, double w1, double w2) {
  double nodes[3] = {w0, w1, w2};
  std::sort(nodes, nodes + 3);
  const double lo = nodes[0], mid = nodes[1], hi = nodes[2];
  const double spread = hi - lo;
  if (spread <= 1.0) return divided_difference2_taylor(lo, mid, hi);
  // exp[lo, mid, hi] = (exp[mid, hi] - exp[lo, mid]) / (hi - lo) with the two first
  // differences written relative to exp(hi) so nothing overflows:
  // exp[mid, hi] = e^hi phi(mid - hi), exp[lo, mid] = e^hi e^(mid - hi) phi(lo - mid).
  // With a spread above 1 the subtraction cancels less than one decimal digit.
  const double upper = exp_phi1(mid - hi);
  const double lower = std::exp(mid - hi) * exp_phi1(lo - mid);
  return std::exp(hi) * ((upper - lower) / spread);
}

double polygon_area_mm2(const std::vector<Eigen::Vector2d>& polygon_mm) {
  const size_t n = polygon_mm.size();
  if (n < 3) return 0.0;
  // Eq. 7.21 with the coordinates taken relative to the first vertex (the same sum, as the
  // formula is translation invariant), which avoids cancellation for a small polygon far
  // from the origin.
  const Eigen::Vector2d& origin = polygon_mm[0];
  double twice_area = 0.0;
  for (size_t j = 1; j + 1 < n; ++j) {
    const Eigen::Vector2d p = polygon_mm[j] - origin;
    const Eigen::Vector2d q = polygon_mm[j + 1] - origin;
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(twice_area);
}

PathLengthPlane fit_path_length_plane(const std::vector<Eigen::Vector2d>& polygon_mm,
                                      const std::vector<double>& path_lengths_mm) {
  const size_t n = polygon_mm.size();
  if (n == 0 || n != path_lengths_mm.size()) {
    throw InputError(located(kWhat, "",
                             "path-length plane needs one length per vertex, got " +
                                 std::to_string(path_lengths_mm.size()) + " lengths for " +
                                 std::to_string(n) + " vertices"));
  }
  // Centre the coordinates so the columns of [x y 1] are well conditioned.
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double mean_length = 0.0;
  for (size_t i = 0; i < n; ++i) {
    require_finite(polygon_mm[i].x(), "vertex x");
    require_finite(polygon_mm[i].y(), "vertex y");
    require_finite(path_lengths_mm[i], "path length");
    centroid += polygon_mm[i];
    mean_length += path_lengths_mm[i];
  }
  centroid /= static_cast<double>(n);
  mean_length /= static_cast<double>(n);
  Eigen::MatrixXd design(n, 2);
  Eigen::VectorXd rhs(n);
  for (size_t i = 0; i < n; ++i) {
    design.row(static_cast<Eigen::Index>(i)) = (polygon_mm[i] - centroid).transpose();
    rhs(static_cast<Eigen::Index>(i)) = path_lengths_mm[i] - mean_length;
  }
  // Complete orthogonal decomposition: the minimum-norm solution when the vertices are
  // collinear or coincide (rank < 2).
  const Eigen::Vector2d slope = design.completeOrthogonalDecomposition().solve(rhs);
  PathLengthPlane plane;
  plane.a = slope.x();
  plane.b = slope.y();
  plane.c = mean_length - slope.dot(centroid);
  return plane;
}

double elementary_beam_transmission_from_vertex_lengths(
    const std::vector<Eigen::Vector2d>& polygon_mm, const std::vector<double>& path_lengths_mm,
    double beta_per_mm) {
  require_beta(beta_per_mm);
  const size_t n = polygon_mm.size();
  if (n != path_lengths_mm.size()) {
    throw InputError(located(kWhat, "", "one path length per polygon vertex is needed"));
  }
  if (n < 3) return 0.0;
  for (size_t i = 0; i < n; ++i) {
    require_finite(polygon_mm[i].x(), "vertex x");
    require_finite(polygon_mm[i].y(), "vertex y");
    require_finite(path_lengths_mm[i], "path length");
  }
  // Green's theorem with the field F(p) = (p - p0) int_0^1 t exp(-beta d(p0 + t (p - p0)))
  // dt, whose divergence is exp(-beta d): edges through p0 contribute nothing (F is
  // tangent to them), every other edge (p_j, p_j+1) contributes the fan triangle
  // (p0, p_j, p_j+1), 2 A_j exp[w0, w_j, w_j+1] with w = -beta d at the vertices. The terms
  // are all positive, so nothing cancels, and no case needs special treatment (b = 0,
  // beta = 0, an edge along an isophote: docs/optics.md). The exponent is measured from
  // the smallest vertex length, so every w <= 0 and the sum cannot overflow.
  const double min_length = *std::min_element(path_lengths_mm.begin(), path_lengths_mm.end());
  const Eigen::Vector2d& p0 = polygon_mm[0];
  const double w0 = -beta_per_mm * (path_lengths_mm[0] - min_length);
  double sum = 0.0;
  for (size_t j = 1; j + 1 < n; ++j) {
    const Eigen::Vector2d e1 = polygon_mm[j] - p0;
    const Eigen::Vector2d e2 = polygon_mm[j + 1] - p0;
    const double twice_area = std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    const double wj = -beta_per_mm * (path_lengths_mm[j] - min_length);
    const double wk = -beta_per_mm * (path_lengths_mm[j + 1] - min_length);
    sum += twice_area * exp_divided_difference2(w0, wj, wk);
  }
  if (sum == 0.0) return 0.0;  // also avoids 0 * inf for absurd negative lengths
  return std::exp(-beta_per_mm * min_length) * sum;
}

double elementary_beam_transmission(const std::vector<Eigen::Vector2d>& polygon_mm, double a,
                                    double b, double c, double beta_per_mm) {
  require_beta(beta_per_mm);
  require_finite(a, "path-length slope a");
  require_finite(b, "path-length slope b");
  require_finite(c, "path-length offset c");
  const PathLengthPlane plane{a, b, c};
  std::vector<double> lengths_mm;
  lengths_mm.reserve(polygon_mm.size());
  for (const Eigen::Vector2d& p : polygon_mm) lengths_mm.push_back(plane.at(p));
  return elementary_beam_transmission_from_vertex_lengths(polygon_mm, lengths_mm, beta_per_mm);
}

}  // namespace facetlab::forward
