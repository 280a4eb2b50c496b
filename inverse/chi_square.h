#pragma once

// The chi-square distribution's upper tail, for the fit's goodness-of-fit and consistency
// checks (inverse/fit_status.h).

namespace facetlab::inverse {

// P(X >= chi2) for X chi-square distributed with dof degrees of freedom: the regularised
// upper incomplete gamma function Q(dof / 2, chi2 / 2), by its series below a + 1 and its
// continued fraction above (Numerical Recipes, ch. 6.2). 1 for chi2 <= 0; NaN for dof < 1.
double chi_square_upper_tail(double chi2, int dof);

}  // namespace facetlab::inverse
