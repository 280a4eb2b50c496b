#include "inverse/chi_square.h"

#include <gtest/gtest.h>

#include <cmath>

namespace facetlab::inverse {
namespace {

// The upper tail by Simpson's rule over the density x^(k/2-1) e^(-x/2) / (2^(k/2) Gamma(k/2)),
// from chi2 to far into the tail: an independent computation for any dof.
double upper_tail_by_quadrature(double chi2, int dof) {
  const double k = dof;
  auto density = [k](double x) {
    return std::exp((0.5 * k - 1.0) * std::log(x) - 0.5 * x - 0.5 * k * std::log(2.0) -
                    std::lgamma(0.5 * k));
  };
  const double end = chi2 + 40.0 * std::sqrt(2.0 * k) + 200.0;
  const int n = 200000;
  const double h = (end - chi2) / n;
  double sum = density(chi2) + density(end);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * density(chi2 + i * h);
  return sum * h / 3.0;
}

TEST(ChiSquare, UpperTailMatchesClosedForms) {
  for (double x : {0.01, 0.5, 1.0, 3.0, 10.0, 40.0}) {
    EXPECT_NEAR(chi_square_upper_tail(x, 1), std::erfc(std::sqrt(0.5 * x)), 1e-12) << x;
    EXPECT_NEAR(chi_square_upper_tail(x, 2), std::exp(-0.5 * x), 1e-12) << x;
    EXPECT_NEAR(chi_square_upper_tail(x, 4), std::exp(-0.5 * x) * (1.0 + 0.5 * x), 1e-12) << x;
  }
}

TEST(ChiSquare, UpperTailMatchesQuadratureForLargeDof) {
  // Around the mean (dof) and the 99.9 % quantile of a fit's few hundred residuals.
  for (int dof : {7, 50, 227}) {
    for (double x : {0.8 * dof, 1.0 * dof, 1.3 * dof, dof + 3.1 * std::sqrt(2.0 * dof)}) {
      const double expected = upper_tail_by_quadrature(x, dof);
      EXPECT_NEAR(chi_square_upper_tail(x, dof), expected, 1e-9 + 1e-7 * expected)
          << dof << " " << x;
    }
  }
}

TEST(ChiSquare, EdgeCases) {
  EXPECT_EQ(chi_square_upper_tail(0.0, 3), 1.0);
  EXPECT_EQ(chi_square_upper_tail(INFINITY, 3), 0.0);
  EXPECT_TRUE(std::isnan(chi_square_upper_tail(1.0, 0)));
}

}  // namespace
}  // namespace facetlab::inverse
