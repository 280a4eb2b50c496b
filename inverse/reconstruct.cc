#include "inverse/reconstruct.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "inverse/cut_fit.h"
#include "inverse/cut_model.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/fit_rounds.h"
#include "inverse/fit_status.h"
#include "inverse/held_parameters.h"
#include "inverse/result_assembly.h"
#include "inverse/round_matching.h"
#include "util/error.h"

namespace facetlab::inverse {
namespace {

// The cut stage's final gate (cut+facets): a brilliant's facets off by 0.1 deg on their own
// move its deep traces by several pixels from where any cut puts them; with the usual 3 px
// the cut stage matched 78-130 of ~530 traces and landed 0.3-0.5 deg off, with 10 px
// 323-355 and 0.15-0.21 deg (docs/reconstruction.md).
constexpr double kCutStageGatePx = 10.0;

void validate_inputs(const forward::Stone& cad, const std::vector<PhotoObservation>& photos,
                     const ReconstructOptions& options) {
  if (cad.facets.empty()) throw InputError("reconstruct: the CAD stone has no facets");
  if (photos.empty()) throw InputError("reconstruct: no photo to fit");
  for (const PhotoObservation& photo : photos) {
    if (photo.detected.empty())
      throw InputError(located(photo.name, "", "no traces detected: nothing to fit"));
    if (!std::isfinite(photo.turn_deg))
      throw InputError(located(photo.name, "turn", "must be a finite angle in degrees"));
  }
  const PriorSigmas& p = options.prior;
  for (double sigma : {p.facet_normal_deg, p.facet_distance_mm, p.seat_tilt_deg, p.seat_offset_mm})
    if (!(sigma > 0) || !std::isfinite(sigma))
      throw InputError("reconstruct: prior sigmas must be finite and > 0");
  if (!(p.laser_tilt_deg >= 0) || !std::isfinite(p.laser_tilt_deg))
    throw InputError("reconstruct: the laser tilt's prior sigma must be finite and >= 0 (0: off)");
  if (!(options.flux_distance_sigma_mm >= 0) || !std::isfinite(options.flux_distance_sigma_mm))
    throw InputError("reconstruct: flux_distance_sigma_mm must be finite and >= 0");
  if (options.gate_schedule_px.empty() || options.max_rounds < 1)
    throw InputError("reconstruct: need a gate schedule and at least one round");
}

// The rounds, the held parameters and the report of one fit with the options' model, from
// `start`: the CAD's values, or the cut stage's of cut+facets. The facets' prior is centred
// on `start` with the CAD tolerances as its spread (the tolerance says how far a facet
// strays from its cut), and a facet the photos do not determine is held there; the seats'
// prior stays centred on the nominal seat.
HeldFacets all_facets_held(std::size_t facets) {
  HeldFacets held;
  for (std::size_t f = 0; f < facets; ++f) {
    held.normals.insert(static_cast<int>(f));
    held.distances.insert(static_cast<int>(f));
  }
  return held;
}

// A fit whose final match is empty determined nothing: every parameter keeps its prior sigma.
void hold_every_parameter(ReconstructResult* result) {
  for (FittedParameter& p : result->parameters) {
    p.sigma = p.prior_sigma;
    p.determined = false;
  }
  result->rms_px = result->rms_cad_px = NAN;
}

struct StageOutcome {
  ReconstructResult result;
  FitParameters parameters;  // the solver's (prior gauge)
};

StageOutcome fit_stage(const forward::Stone& cad, const std::vector<PhotoObservation>& photos,
                       const ReconstructOptions& options, const FitParameters& start) {
  const auto start_time = std::chrono::steady_clock::now();
  ReconstructResult result;
  auto progress = [&](const std::string& line) {
    result.log.push_back(line);
    if (options.progress) options.progress(line);
  };

  const FitParameters& prior = start;
  std::optional<CutModel> cut;
  if (options.model == StoneModel::kCut) cut = cut_model_of(cad, options);
  if (options.model == StoneModel::kTiers) cut = tier_model_of(cad, options);
  // The coarse first passes' tier model (only with free facets, and only when asked for).
  std::optional<CutModel> coarse;
  if (options.coarse_passes > 0 && !cut) coarse = tier_model_of(cad, options);
  ProblemSetup setup;
  setup.photos = &photos;
  setup.cad = &cad;
  setup.prior = &prior;
  setup.options = &options;
  setup.cut = cut ? &*cut : nullptr;
  setup.coarse = coarse ? &*coarse : nullptr;

  FitState state;
  state.parameters = start;
  if (coarse) state.coarse_values = coarse->cad_values;
  if (cut) state.cut_values = cut->cad_values;
  state.flux_weight = options.match_flux_weight;

  PassContext context;
  context.setup = &setup;
  context.cad = &cad;
  context.photos = &photos;
  context.options = &options;
  context.result = &result;
  context.progress = progress;
  RoundsOutcome rounds;
  bool nothing_matched = false;
  try {
    rounds = run_rounds(context, start, &state);
  } catch (const NothingMatched& e) {
    // Reported, not refused: the CAD at its nominal pose, every parameter held, unreliable.
    progress(e.what());
    nothing_matched = true;
    state.parameters = start;
    state.cut_values = cut ? cut->cad_values : std::vector<double>{};
    rounds.cad_prediction = simulate(cad, start, photos, options, {});
    setup.held = all_facets_held(cad.facets.size());
  }

  // Which parameters the photos determine; the rest go back to the prior and stay there.
  HeldParameters held;
  if (!nothing_matched) held = hold_undetermined(context, rounds.matches.matched, prior, &state);

  // The final state: re-simulated, matched with the last gate, reported.
  RoundMatches final_round =
      match_beams(simulate(cad, state.parameters, photos, options, state.flux_sigmas), photos,
                  options.gate_schedule_px.back(), false, state.flux_weight, state.flux_scales);
  if (!cut && !nothing_matched)
    hold_unconfirmed_normals(context, rounds.matches.matched, prior, &state, &held.covariance,
                             &final_round);
  if (nothing_matched) final_round.matched.clear();
  assemble_result(context, state, rounds.cad_prediction, final_round, held, &result);
  if (final_round.matched.empty()) hold_every_parameter(&result);
  judge_fit(context, state, final_round, &result);
  result.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  char line[160];
  std::snprintf(line, sizeof line, "done: %d traces matched, rms %.3f px (CAD %.3f px), %.2f s, %s",
                result.matched, result.rms_px, result.rms_cad_px, result.time_s,
                result.status.c_str());
  progress(line);
  return {std::move(result), std::move(state.parameters)};
}

}  // namespace

ReconstructResult reconstruct(const forward::Stone& cad,
                              const std::vector<PhotoObservation>& photos,
                              const ReconstructOptions& options) {
  validate_inputs(cad, photos, options);
  const FitParameters prior = initial_parameters(cad, static_cast<int>(photos.size()));
  if (options.model != StoneModel::kCutThenFacets)
    return fit_stage(cad, photos, options, prior).result;

  // The cut first: a handful of values that wrong first matches cannot bend, fitted with a
  // final gate of kCutStageGatePx since the facets' own errors, which the cut cannot
  // express, move traces by pixels; then every facet free from there.
  ReconstructOptions cut_options = options;
  cut_options.model = StoneModel::kCut;
  for (double& gate_px : cut_options.gate_schedule_px) gate_px = std::max(gate_px, kCutStageGatePx);
  cut_options.progress = [&options](const std::string& line) {
    if (options.progress) options.progress("cut stage: " + line);
  };
  const StageOutcome cut = fit_stage(cad, photos, cut_options, prior);
  ReconstructOptions facet_options = options;
  facet_options.model = StoneModel::kFacets;
  StageOutcome facets = fit_stage(cad, photos, facet_options, cut.parameters);
  ReconstructResult& result = facets.result;
  std::vector<std::string> log;
  for (const std::string& line : cut.result.log) log.push_back("cut stage: " + line);
  log.insert(log.end(), result.log.begin(), result.log.end());
  result.log = std::move(log);
  result.rounds += cut.result.rounds;
  result.solver_iterations += cut.result.solver_iterations;
  result.time_s += cut.result.time_s;
  return result;
}

}  // namespace facetlab::inverse
