// Tests of forward/absorption.h: the flux factor of an elementary beam in an absorbing
// stone (thesis ch. 7.3, eq. 7.11-7.33) and the worked example of ch. 7.4.2 (eq. 7.44-7.45).
// Independent references: a brute-force Gauss quadrature written here, the seed's own edge
// sum eq. 7.30 in its regular case, closed forms derived in the comments.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "forward/absorption.h"
#include "forward/optics/mueller.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Polygon = std::vector<Eigen::Vector2d>;

// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n, standard recurrence).
void gauss_legendre(int n, std::vector<double>* nodes, std::vector<double>* weights) {
  nodes->clear();
  weights->clear();
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-16) break;
    }
    nodes->push_back(0.5 * (1.0 - x));
    weights->push_back(1.0 / ((1.0 - x * x) * dp * dp));  // 2/((1-x^2)P'^2), halved
  }
}

// Brute force: fan from the centroid, each triangle split into m^2 sub-triangles, each
// integrated with a collapsed (Duffy) n x n Gauss-Legendre rule.
template <typename F>
double brute_force_integral(const Polygon& polygon, const F& f, int m = 8, int n = 10) {
  std::vector<double> x, w;
  gauss_legendre(n, &x, &w);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : polygon) centre += p;
  centre /= static_cast<double>(polygon.size());
  auto triangle = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& c) {
    const double twice_area = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double u = x[i], v = x[j];
        const Eigen::Vector2d p = a + u * (b - a) + u * v * (c - b);
        sum += w[i] * w[j] * u * f(p);
      }
    }
    return twice_area * sum;
  };
  double total = 0.0;
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Eigen::Vector2d& a = centre;
    const Eigen::Vector2d& b = polygon[k];
    const Eigen::Vector2d& c = polygon[(k + 1) % polygon.size()];
    auto at = [&](int i, int j) -> Eigen::Vector2d {
      return a + (static_cast<double>(i) / m) * (b - a) + (static_cast<double>(j) / m) * (c - a);
    };
    for (int i = 0; i < m; ++i) {
      for (int j = 0; i + j < m; ++j) {
        total += triangle(at(i, j), at(i + 1, j), at(i, j + 1));
        if (i + j + 2 <= m) total += triangle(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
      }
    }
  }
  return total;
}

double brute_force_transmission(const Polygon& polygon, double a, double b, double c, double beta) {
  return brute_force_integral(polygon, [&](const Eigen::Vector2d& p) {
    return std::exp(-beta * (a * p.x() + b * p.y() + c));
  });
}

// Thesis eq. 7.30 literally (regular case: beta != 0, b != 0, no edge along an isophote),
// for a counter-clockwise polygon.
double eq_7_30(const Polygon& polygon, double a, double b, double c, double beta) {
  double sum = 0.0;
  const size_t n = polygon.size();
  for (size_t j = 0; j < n; ++j) {
    const Eigen::Vector2d& p = polygon[j];
    const Eigen::Vector2d& q = polygon[(j + 1) % n];
    sum += (q.x() - p.x()) *
           (std::exp(-beta * (a * q.x() + b * q.y())) - std::exp(-beta * (a * p.x() + b * p.y()))) /
           (a * (p.x() - q.x()) + b * (p.y() - q.y()));
  }
  return std::exp(-beta * c) / (beta * beta * b) * sum;
}

// A random convex polygon: sorted angles on a rotated ellipse, counter-clockwise.
Polygon random_convex_polygon(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int count = 3 + static_cast<int>(7 * u(rng));
  std::vector<double> angles;
  for (int i = 0; i < count; ++i) angles.push_back(2 * kPi * u(rng));
  std::sort(angles.begin(), angles.end());
  const double ra = 0.3 + 1.7 * u(rng), rb = 0.3 + 1.7 * u(rng), rot = 2 * kPi * u(rng);
  const Eigen::Vector2d centre(4 * u(rng) - 2, 4 * u(rng) - 2);
  Polygon polygon;
  for (double t : angles) {
    const Eigen::Vector2d e(ra * std::cos(t), rb * std::sin(t));
    polygon.emplace_back(centre.x() + std::cos(rot) * e.x() - std::sin(rot) * e.y(),
                         centre.y() + std::sin(rot) * e.x() + std::cos(rot) * e.y());
  }
  return polygon;
}

double relative(double value, double reference) {
  return std::abs(value - reference) / std::abs(reference);
}

// An irregular pentagon around the origin (|x|, |y| <= 1), counter-clockwise, with one
// edge from (0.9, -0.3) to (0.5, 0.5) along the direction (-1, 2).
const Polygon kPentagon = {{-0.6, -0.7}, {0.9, -0.3}, {0.5, 0.5}, {-0.1, 0.8}, {-0.9, 0.1}};

TEST(AbsorptionClear, ZeroBetaGivesTheArea) {
  // eq. 7.20-7.21: with beta = 0 the integral is the area (shoelace formula).
  const Polygon square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(elementary_beam_transmission(square, 0.3, -0.2, 7.0, 0.0), 4.0);
  EXPECT_DOUBLE_EQ(polygon_area_mm2(square), 4.0);
  std::mt19937 rng(1);
  for (int i = 0; i < 50; ++i) {
    const Polygon p = random_convex_polygon(rng);
    EXPECT_LT(relative(elementary_beam_transmission(p, 1.0, 2.0, 3.0, 0.0), polygon_area_mm2(p)),
              1e-14);
  }
}

TEST(AbsorptionClear, ConstantPathLengthGivesAreaTimesBeer) {
  // eq. 7.24-7.26: d = c everywhere, Phi = exp(-beta c) P_S.
  EXPECT_LT(relative(elementary_beam_transmission(kPentagon, 0.0, 0.0, 5.0, 0.2),
                     std::exp(-1.0) * polygon_area_mm2(kPentagon)),
            1e-15);
}

TEST(AbsorptionWorkedExample, FluxesOfEq744And745) {
  // Ch. 7.4.2: right triangle with legs sqrt(2) mm (P_S = 1 mm^2), path lengths 9.25 mm
  // at A and B and 9.5 mm at C, beta = 200 / m = 0.2 / mm, glass n = 1.5.
  const double leg = std::sqrt(2.0);
  const Polygon triangle = {{0, 0}, {leg, 0}, {0, leg}};
  const PathLengthPlane plane = fit_path_length_plane(triangle, {9.25, 9.25, 9.5});
  const double factor_mm2 = elementary_beam_transmission(triangle, plane.a, plane.b, plane.c, 0.2);
  // Closed form for a triangle with values x, x, y of the exponent (w = -beta d):
  // 2 A exp[x, x, y] = 2 A (e^y - e^x - (y - x) e^x) / (y - x)^2.
  const double x = -0.2 * 9.25, y = -0.2 * 9.5;
  const double closed =
      2.0 * (std::exp(y) - std::exp(x) - (y - x) * std::exp(x)) / ((y - x) * (y - x));
  EXPECT_LT(relative(factor_mm2, closed), 1e-11);
  // Mueller product of eq. 7.39 (normal entry, two total reflections at 45 degrees, exit at
  // atan(1/4); the planes of incidence coincide, so no rotations).
  const Mat4<double> m_t1 = mueller_transmission(fresnel(1.0, 1.0, 1.5));
  const Mat4<double> m_r = mueller_reflection(fresnel(std::cos(kPi / 4), 1.5, 1.0));
  const Mat4<double> m_t4 = mueller_transmission(fresnel(std::cos(std::atan(0.25)), 1.5, 1.0));
  const Mat4<double> m = m_t4 * m_r * m_r * m_t1;
  // Input irradiance 1 W/m^2 = 1e-6 W/mm^2; flux in W.
  const Vec4<double> phi_ua = 1e-6 * factor_mm2 * (m * Vec4<double>(1, 0, 0, 0));
  const Vec4<double> phi_ca = 1e-6 * factor_mm2 * (m * Vec4<double>(1, 0, 0, 1));
  const double printed_ua[4] = {0.142, -0.001, 0.000, 0.000};  // eq. 7.44, x 1e-6 W
  const double printed_ca[4] = {0.142, -0.001, 0.137, 0.040};  // eq. 7.45, x 1e-6 W
  for (int i = 0; i < 4; ++i) {
    // Three printed decimals: tolerance half a unit of the last digit.
    EXPECT_NEAR(phi_ua(i) * 1e6, printed_ua[i], 0.0005) << i;
    EXPECT_NEAR(phi_ca(i) * 1e6, printed_ca[i], 0.0005) << i;
  }
  // Unrounded the mean transmission is 0.15465 (e^-1.85 = 0.15724 at A, B; 0.14957 at C).
  EXPECT_NEAR(factor_mm2, 0.15465, 5e-6);
}

TEST(AbsorptionStable, MatchesBruteForceOnRandomPolygons) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const Polygon p = random_convex_polygon(rng);
    const double a = 2 * u(rng) - 1, b = 2 * u(rng) - 1, c = 10 * u(rng);
    const double beta = 3 * u(rng);
    const double reference = brute_force_transmission(p, a, b, c, beta);
    EXPECT_LT(relative(elementary_beam_transmission(p, a, b, c, beta), reference), 1e-10) << trial;
    // The seed's own eq. 7.30 agrees in its regular case (moderate beta b).
    if (std::abs(beta * b) > 0.1) {
      EXPECT_LT(relative(eq_7_30(p, a, b, c, beta), reference), 1e-10) << trial;
    }
    // Orientation does not matter.
    const Polygon reversed(p.rbegin(), p.rend());
    EXPECT_LT(relative(elementary_beam_transmission(reversed, a, b, c, beta),
                       elementary_beam_transmission(p, a, b, c, beta)),
              1e-14);
  }
}

TEST(AbsorptionStable, SpecialCasesAreContinuous) {
  // b = 0 (y-axis along the isophotes), beta -> 0, and an edge along an isophote, compared
  // with perturbations of 1e-9. On this pentagon (|x|, |y| <= 1, beta <= 0.5) the exact
  // first-order change is below 1e-9 relative, so 1e-9 catches any loss of precision.
  const Polygon& p = kPentagon;
  const double beta = 0.5;
  // b = 0.
  const double at_b0 = elementary_beam_transmission(p, 0.7, 0.0, 2.0, beta);
  EXPECT_LT(relative(elementary_beam_transmission(p, 0.7, 1e-9, 2.0, beta), at_b0), 1e-9);
  EXPECT_LT(relative(elementary_beam_transmission(p, 0.7, -1e-9, 2.0, beta), at_b0), 1e-9);
  EXPECT_LT(relative(at_b0, brute_force_transmission(p, 0.7, 0.0, 2.0, beta)), 1e-12);
  // a = 0 as well as b = 0 gives eq. 7.26.
  // Edge (0.9, -0.3) -> (0.5, 0.5) has direction (-0.4, 0.8): a = 2, b = 1 is constant along
  // it (a dx + b dy = -0.8 + 0.8 = 0, eq. 7.31).
  const double at_parallel = elementary_beam_transmission(p, 2.0, 1.0, 3.0, beta);
  EXPECT_LT(relative(elementary_beam_transmission(p, 2.0 + 1e-9, 1.0, 3.0, beta), at_parallel),
            1e-9);
  EXPECT_LT(relative(at_parallel, brute_force_transmission(p, 2.0, 1.0, 3.0, beta)), 1e-12);
  // beta -> 0 with path lengths of ~1 mm.
  const double area = polygon_area_mm2(p);
  const double at_beta0 = elementary_beam_transmission(p, 0.2, -0.3, 0.5, 0.0);
  const double at_beta_tiny = elementary_beam_transmission(p, 0.2, -0.3, 0.5, 1e-9);
  EXPECT_LT(relative(at_beta_tiny, at_beta0), 1e-9);
  // Sharper: to first order Phi = A (1 - beta d(centroid)) (d is linear), the second-order
  // term is ~1e-18 here, so the result must agree to rounding.
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double twice_area = 0.0;
  for (size_t j = 0; j < p.size(); ++j) {
    const Eigen::Vector2d& q0 = p[j];
    const Eigen::Vector2d& q1 = p[(j + 1) % p.size()];
    const double cross = q0.x() * q1.y() - q1.x() * q0.y();
    twice_area += cross;
    centroid += (q0 + q1) * cross;
  }
  centroid /= 3.0 * twice_area;
  const double d_centroid = 0.2 * centroid.x() - 0.3 * centroid.y() + 0.5;
  EXPECT_LT(relative(at_beta_tiny, area * (1.0 - 1e-9 * d_centroid)), 1e-14);
}

TEST(AbsorptionStable, Eq730LosesPrecisionWhereThisDoesNot) {
  // Why the edge sum of eq. 7.30 is not used as printed: at beta b = 1e-9 its terms are
  // ~1/(beta b) and cancel; the fan form stays within 1e-12 of the brute force.
  const double reference = brute_force_transmission(kPentagon, 0.7, 1e-9, 2.0, 1.0);
  EXPECT_LT(relative(elementary_beam_transmission(kPentagon, 0.7, 1e-9, 2.0, 1.0), reference),
            1e-12);
  EXPECT_GT(relative(eq_7_30(kPentagon, 0.7, 1e-9, 2.0, 1.0), reference), 1e-10);
}

TEST(AbsorptionStable, HugeBetaNeitherOverflowsNorGoesNegative) {
  std::mt19937 rng(4);
  for (double beta : {50.0, 1000.0}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Polygon p = random_convex_polygon(rng);
      const double value = elementary_beam_transmission(p, 0.3, 0.2, 9.0, beta);
      EXPECT_TRUE(std::isfinite(value));
      EXPECT_GE(value, 0.0);
    }
  }
  // Path lengths 0, 1, 2 mm on the unit right triangle (2A = 1): with x = -beta, y = -2 beta,
  // exp[0, x, y] = 1/(x y) + e^x / (x (x - y)) + e^y / (y (y - x))
  //             = 1 / (2 beta^2) - e^-beta / beta^2 + e^(-2 beta) / (2 beta^2).
  const Polygon triangle = {{0, 0}, {1, 0}, {0, 1}};
  for (double beta : {3.0, 30.0, 1000.0}) {
    const double expected = 1.0 / (2 * beta * beta) - std::exp(-beta) / (beta * beta) +
                            std::exp(-2 * beta) / (2 * beta * beta);
    EXPECT_LT(relative(elementary_beam_transmission(triangle, 1.0, 2.0, 0.0, beta), expected),
              1e-14)
        << beta;
  }
  // Underflow: beta d >= 9000 everywhere, the flux is 0, not NaN.
  EXPECT_EQ(elementary_beam_transmission(triangle, 0.0, 0.0, 9.0, 1000.0), 0.0);
}

TEST(AbsorptionDividedDifference, KnownValuesAndContinuity) {
  // exp[w, w, w] = exp(w) / 2 (f'' / 2!).
  for (double w : {0.0, -1.0, -50.0, 3.0}) {
    EXPECT_LT(relative(exp_divided_difference2(w, w, w), 0.5 * std::exp(w)), 1e-15);
  }
  // Symmetric in its arguments.
  EXPECT_DOUBLE_EQ(exp_divided_difference2(-0.1, -2.0, -0.7),
                   exp_divided_difference2(-2.0, -0.7, -0.1));
  // Continuous across the switch from series (spread <= 1) to differences (> 1).
  const double below = exp_divided_difference2(0.0, -0.4, -1.0);
  const double above = exp_divided_difference2(0.0, -0.4, std::nextafter(-1.0, -2.0));
  EXPECT_LT(relative(below, above), 1e-15);
  // The simplex integral (Hermite-Genocchi) by brute force, for close and far nodes.
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d(0.0, -1e-6, -2e-6), Eigen::Vector3d(-0.2, -0.9, -0.5),
        Eigen::Vector3d(0.0, -3.0, -3.0 - 1e-7), Eigen::Vector3d(-1.0, -6.0, -2.0)}) {
    const Polygon simplex = {{0, 0}, {1, 0}, {0, 1}};
    const double reference = brute_force_integral(simplex, [&](const Eigen::Vector2d& l) {
      return std::exp(w(0) + l.x() * (w(1) - w(0)) + l.y() * (w(2) - w(0)));
    });
    EXPECT_LT(relative(exp_divided_difference2(w(0), w(1), w(2)), reference), 1e-13)
        << w.transpose();
  }
  EXPECT_EQ(exp_phi1(0.0), 1.0);
  EXPECT_LT(relative(exp_phi1(1e-10), 1.0 + 0.5e-10), 1e-16);
}

TEST(AbsorptionPlaneFit, RecoversLinearPathLengths) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 20; ++trial) {
    const Polygon p = random_convex_polygon(rng);
    const PathLengthPlane truth{0.37, -1.2, 8.5};
    std::vector<double> lengths;
    for (const auto& v : p) lengths.push_back(truth.at(v));
    const PathLengthPlane fit = fit_path_length_plane(p, lengths);
    EXPECT_NEAR(fit.a, truth.a, 1e-13);
    EXPECT_NEAR(fit.b, truth.b, 1e-13);
    EXPECT_NEAR(fit.c, truth.c, 1e-13);
    EXPECT_LT(relative(elementary_beam_transmission_from_vertex_lengths(p, lengths, 0.4),
                       elementary_beam_transmission(p, fit.a, fit.b, fit.c, 0.4)),
              1e-14);
  }
  // Collinear vertices (a zero-area sliver) still fit their lengths and integrate to 0.
  const Polygon sliver = {{0, 0}, {1, 1}, {2, 2}};
  const PathLengthPlane fit = fit_path_length_plane(sliver, {1.0, 2.0, 3.0});
  EXPECT_NEAR(fit.at({1, 1}), 2.0, 1e-14);
  EXPECT_EQ(elementary_beam_transmission(sliver, fit.a, fit.b, fit.c, 0.3), 0.0);
}

TEST(AbsorptionInput, BadInputThrowsOneLine) {
  const Polygon triangle = {{0, 0}, {1, 0}, {0, 1}};
  EXPECT_THROW(elementary_beam_transmission(triangle, 0, 0, 1, -0.1), InputError);
  EXPECT_THROW(elementary_beam_transmission(triangle, NAN, 0, 1, 0.1), InputError);
  EXPECT_THROW(elementary_beam_transmission(triangle, 0, 0, 1, INFINITY), InputError);
  EXPECT_THROW(fit_path_length_plane(triangle, {1.0, 2.0}), InputError);
  EXPECT_THROW(fit_path_length_plane({}, {}), InputError);
  try {
    elementary_beam_transmission(triangle, 0, 0, 1, -0.1);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  // Fewer than three vertices: no area, no flux.
  EXPECT_EQ(elementary_beam_transmission({{0, 0}, {1, 0}}, 0, 0, 1, 0.1), 0.0);
}

}  // namespace
}  // namespace facetlab::forward
