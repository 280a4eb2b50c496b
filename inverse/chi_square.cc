#include "inverse/chi_square.h"

#include <cmath>

namespace facetlab::inverse {
namespace {

constexpr int kMaxTerms = 500;
constexpr double kRelativeTolerance = 1e-14;

// P(a, x) by its series, for x < a + 1.
double lower_by_series(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < kMaxTerms; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kRelativeTolerance) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Q(a, x) by its continued fraction (modified Lentz), for x >= a + 1.
double upper_by_continued_fraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int n = 1; n < kMaxTerms; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kRelativeTolerance) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double chi_square_upper_tail(double chi2, int dof) {
  if (dof < 1) return NAN;
  if (!(chi2 > 0)) return 1.0;
  if (!std::isfinite(chi2)) return 0.0;
  const double a = 0.5 * dof, x = 0.5 * chi2;
  return x < a + 1.0 ? 1.0 - lower_by_series(a, x) : upper_by_continued_fraction(a, x);
}

}  // namespace facetlab::inverse
