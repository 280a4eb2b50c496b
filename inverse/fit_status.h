#pragma once

// Whether a fit can be trusted (docs/reconstruction.md, "Status"): the chi-square of its
// final residuals against the detections' sigmas (failing it inflates the moved parameters'
// sigmas), the leave-out consistency of its facets and photos (inverse/fit_consistency.h),
// and the status with its reasons.

#include <vector>

#include "inverse/fit_rounds.h"
#include "inverse/reconstruct.h"
#include "inverse/round_matching.h"

namespace facetlab::inverse {

// The chi-square check fails below this p-value.
constexpr double kChiSquareMinP = 1e-3;
// Residuals more than this many times the detections' sigmas (sigma_scale) are "well above
// the noise": the model, the matches or the sigmas are wrong, not just a little optimistic.
constexpr double kWellAboveNoise = 2.0;
// Fewer matched residuals than this many per free parameter leave the fit without the
// redundancy that would show a wrong match.
constexpr double kMinResidualsPerParameter = 2.0;
// A facet moved by more than this many CAD tolerances (prior sigmas) on fewer than
// kFewTraces matched traces: nothing but those traces says it is there.
constexpr double kFarOutsideTolerance = 2.0;
// The family-wise false-alarm rate of the consistency checks (Bonferroni over the groups).
constexpr double kConsistencyAlarmRate = 0.01;

// The parameters the fit moved: those its covariance gave a sigma (determined ones, and
// every seat and laser parameter), with a cut model its values rather than the facets.
int free_parameter_count(const std::vector<FittedParameter>& parameters);

// The chi-square of the matched traces' residuals in units of their fit sigmas.
ChiSquareCheck chi_square_check(const std::vector<MatchedTrace>& matched,
                                const std::vector<PhotoObservation>& photos,
                                const ReconstructOptions& options, int free_parameters);

// Multiplies the sigmas of the moved parameters and of the facets' deviations by
// check.sigma_scale.
void inflate_sigmas(const ChiSquareCheck& check, ReconstructResult* result);

// The checks and the status of an assembled result from its final match (empty when
// nothing matched). Free facets only get the consistency checks.
void judge_fit(const PassContext& context, const FitState& state, const RoundMatches& final_round,
               ReconstructResult* result);

}  // namespace facetlab::inverse
