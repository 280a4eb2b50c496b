#pragma once

// The parameters a fit holds at their prior (docs/reconstruction.md, "Covariance and held
// parameters"): those whose posterior sigma says the photos do not determine them, and the
// facet normals the final match does not confirm.

#include <set>
#include <string>
#include <vector>

#include "forward/stone.h"
#include "inverse/cut_fit.h"
#include "inverse/fit_covariance.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_rounds.h"
#include "inverse/round_matching.h"

namespace facetlab::inverse {

// The covariance at the end of the holding solves, and what a cut model held.
struct HeldParameters {
  FitCovariance covariance;  // of every block (with a cut, the facets' part of cut_covariance)
  CutCovariance cut_covariance;
  std::set<int> held_cut_values;  // the cut model's values held at the CAD
};

// With the distances free: solves the rounds' matches, computes the covariance and holds
// at the prior what it leaves undetermined (a cut's values, or the facets' blocks in
// context.setup->held), solving once more without them.
HeldParameters hold_undetermined(const PassContext& context,
                                 const std::vector<MatchedTrace>& matched,
                                 const FitParameters& prior, FitState* state);

// Free facets: holds the normals the final match does not confirm (unconfirmed_normals)
// too, solves without the traces that meet them and redoes the final match.
void hold_unconfirmed_normals(const PassContext& context, const std::vector<MatchedTrace>& matched,
                              const FitParameters& prior, FitState* state,
                              FitCovariance* covariance, RoundMatches* final_round);

// The facet normals not held that the final match does not confirm: those no matched
// trace meets, and those only one trace meets whose flux disagrees. The covariance gives
// them a sigma from the fit's own matches, which the final re-simulation and match no
// longer reproduce (a brilliant's upper girdle facets, 0.2-0.3 deg off), or from one trace
// that fits the normal whatever it is: a sibling path's sliver may have taken the true
// path's detection, 4x brighter than it (0.4 deg off: docs/reconstruction.md). Nothing
// confirms them, so they are held at the prior too.
std::set<int> unconfirmed_normals(const std::vector<MatchedTrace>& final_matches,
                                  const std::vector<PhotoObservation>& photos,
                                  const FitState& state, const HeldFacets& held,
                                  std::size_t facets);

}  // namespace facetlab::inverse
