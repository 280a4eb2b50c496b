#pragma once

// The result of one fit (inverse/reconstruct.h, ReconstructResult): the final match's
// residuals and counts, per photo the CAD's and the fit's traces and the fitted pose, the
// fitted stone in the gauge of its report, and every parameter and facet with its sigma.

#include <vector>

#include "inverse/fit_rounds.h"
#include "inverse/held_parameters.h"
#include "inverse/reconstruct.h"
#include "inverse/round_matching.h"

namespace facetlab::inverse {

// Fills *result (but its log, rounds, solver iterations and time) from the fit's final
// state and final match; cad_prediction is the CAD stone's prediction per photo.
void assemble_result(const PassContext& context, const FitState& state,
                     const std::vector<std::vector<PredictedBeam>>& cad_prediction,
                     const RoundMatches& final_round, const HeldParameters& held,
                     ReconstructResult* result);

}  // namespace facetlab::inverse
