#pragma once

// The simulate/match/fit rounds of one fit (inverse/reconstruct.h): per round the passes
// that re-match with a shrinking gate and fit, the first round tried with several matching
// variants, the facet search once the matches settle, and the distances set free at the end.

#include <functional>
#include <string>
#include <vector>

#include "forward/stone.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/flux_agreement.h"
#include "inverse/reconstruct.h"
#include "inverse/round_matching.h"
#include "util/error.h"

namespace facetlab::inverse {

// What the rounds carry from pass to pass: the parameters and the matching's flux state.
struct FitState {
  FitParameters parameters;
  std::vector<double> coarse_values;  // the coarse passes' tier model's
  std::vector<double> cut_values;     // the cut model's (inverse/cut_model.h)
  std::vector<double> flux_scales;    // per photo; empty until a pass after the first matched
  double flux_weight = 0.0;           // of the matching, per decade^2 (supported_flux_weight)
  FluxSigmasByPath flux_sigmas;       // from the last distance slopes; empty before
};

// What every pass reads, and the result whose log and counters it adds to.
struct PassContext {
  ProblemSetup* setup = nullptr;
  const forward::Stone* cad = nullptr;
  const std::vector<PhotoObservation>* photos = nullptr;
  const ReconstructOptions* options = nullptr;
  ReconstructResult* result = nullptr;
  std::function<void(const std::string&)> progress;
};

// The matches of the rounds' end, and the CAD's own prediction (for the report).
struct RoundsOutcome {
  RoundMatches matches;
  std::vector<std::vector<PredictedBeam>> cad_prediction;  // per photo
};

// What the rounds throw when no predicted trace matches a detected one: the fit then
// reports the CAD, with status "unreliable" (inverse/fit_status.h).
class NothingMatched : public InputError {
 public:
  using InputError::InputError;
};

// Runs the rounds from `start` (state->parameters) until the matches settle with the
// distances free, or the rounds run out; sets result->rounds.
RoundsOutcome run_rounds(const PassContext& context, const FitParameters& start, FitState* state);

// The largest change between two parameter sets, in units of 0.01 deg (normals, seats,
// laser tilts) and 1 um (distances, offsets).
double largest_step(const FitParameters& a, const FitParameters& b);

}  // namespace facetlab::inverse
