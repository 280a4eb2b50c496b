#pragma once

// What the fit's own checks found (inverse/fit_status.h): the chi-square of its final
// residuals and whether its facets and photos agree with each other.

#include <cmath>
#include <string>

namespace facetlab::inverse {

// The final residuals against the detections' sigmas (floored at min_sigma_px).
struct ChiSquareCheck {
  double chi2 = 0.0;
  int residuals = 0;        // two per matched trace
  int free_parameters = 0;  // the parameters the fit moved (held ones not counted)
  int dof = 0;              // residuals - free parameters
  double p_value = NAN;     // P(chi-square >= chi2); NaN without degrees of freedom
  bool passed = true;
  // sqrt(chi2 / dof) when the check fails, else 1: the factor applied to the sigmas of the
  // parameters the fit moved.
  double sigma_scale = 1.0;
};

// One group of traces (a facet's, a photo's) left out: how well the rest predict it.
struct GroupConsistency {
  std::string name;  // the facet's, or "photo_N"
  int traces = 0;
  double chi2 = 0.0;  // of the left-out predictions, the noise scaled by sigma_scale
  int dof = 0;        // 0: the rest predict nothing of the group (no test)
  double p_value = 1.0;
  bool consistent = true;
};

}  // namespace facetlab::inverse
