#pragma once

// Whether the fit's parts agree (docs/reconstruction.md, "Status"): for each facet, do the
// other traces predict the traces that meet it; with several photos, does each photo agree
// with the rest.
//
// Leaving a group of traces out and refitting is done exactly for the fit linearised at
// its solution, with no refit: with J the whitened Jacobian of every residual (traces and
// priors) and H = J (J^T J)^-1 J^T, a group g's residuals predicted by the fit without it
// are e = (I - H_gg)^-1 r_g, of covariance (I - H_gg)^-1, so r_g^T (I - H_gg)^-1 r_g is
// chi-square distributed with as many degrees of freedom as g has residuals (the group
// deletion statistic of regression diagnostics). Directions of r_g that the group's own
// parameters fit alone (eigenvalues of I - H_gg below kMinUnexplained) say nothing about the
// rest and are left out, with their degrees of freedom.

#include <string>
#include <vector>

#include "inverse/fit_checks.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"

namespace facetlab::inverse {

struct FitConsistency {
  bool valid = false;  // false: the problem could not be analysed (no trace, singular)
  std::vector<GroupConsistency> facets;  // one per CAD facet
  std::vector<GroupConsistency> photos;  // one per photo, with two photos or more
};

// Eigenvalues of I - H_gg below this are directions the group fits by itself.
constexpr double kMinUnexplained = 0.1;

// The checks at `parameters` for the free-facet problem of `matched` (setup as the final
// solve had it). noise_scale divides every residual (>= 1: the chi-square check's
// inflation, so that a fit whose noise is underestimated everywhere flags only the groups
// that disagree beyond that).
FitConsistency leave_out_consistency(const ProblemSetup& setup,
                                     const std::vector<MatchedTrace>& matched,
                                     FitParameters parameters, double noise_scale);

}  // namespace facetlab::inverse
