#include "inverse/held_parameters.h"

#include <string>

#include "inverse/cut_model.h"
#include "inverse/facet_search.h"
#include "inverse/fit_problem.h"
#include "inverse/match_costs.h"

namespace facetlab::inverse {
namespace {

// Whether a matched trace's flux agrees with its beam's as an exact prediction's would: a
// flux cost below 1 at the fit's flux weight, without the beam's own flux sigma. A trace's
// two coordinates fit any normal (two degrees of freedom); its flux is a third number.
bool flux_agrees(const MatchedTrace& m, const std::vector<PhotoObservation>& photos,
                 const std::vector<double>& flux_scales, double flux_weight) {
  const DetectedTrace& d = photos[m.photo].detected[m.detected];
  if (!(flux_weight > 0) || !(m.beam.flux_w > 0) || !(d.flux > 0) ||
      m.photo >= static_cast<int>(flux_scales.size()))
    return false;  // nothing checks it
  return pair_flux_cost(flux_weight, m.beam.flux_w, 0.0, d, flux_scales[m.photo]) < 1.0;
}

// The matches whose path meets none of `facets`.
std::vector<MatchedTrace> avoiding(const std::vector<MatchedTrace>& matches,
                                   const std::set<int>& facets) {
  std::vector<MatchedTrace> kept;
  for (const MatchedTrace& m : matches)
    if (!meets_any(m.beam.path, facets)) kept.push_back(m);
  return kept;
}

// "normal of crown_1, distance of table, ...": the held blocks, for the progress log.
std::string held_blocks(const forward::Stone& cad, const HeldFacets& held) {
  std::string names;
  auto add = [&](const char* block, int facet) {
    names += (names.empty() ? "" : ", ") + std::string(block) + cad.facets[facet].name;
  };
  for (int facet : held.normals) add("normal of ", facet);
  for (int facet : held.distances) add("distance of ", facet);
  return names;
}

}  // namespace

std::set<int> unconfirmed_normals(const std::vector<MatchedTrace>& final_matches,
                                  const std::vector<PhotoObservation>& photos,
                                  const FitState& state, const HeldFacets& held,
                                  std::size_t facets) {
  const std::vector<int> met = traces_per_facet(final_matches, facets);
  std::vector<bool> flux_checked(facets, false);
  for (const MatchedTrace& m : final_matches)
    if (flux_agrees(m, photos, state.flux_scales, state.flux_weight))
      for (int f : m.beam.path) flux_checked[f] = true;
  std::set<int> unconfirmed;
  for (std::size_t f = 0; f < facets; ++f) {
    const bool confirmed = met[f] >= 2 || (met[f] == 1 && flux_checked[f]);
    if (!confirmed && held.normals.count(static_cast<int>(f)) == 0)
      unconfirmed.insert(static_cast<int>(f));
  }
  return unconfirmed;
}

HeldParameters hold_undetermined(const PassContext& context,
                                 const std::vector<MatchedTrace>& matched,
                                 const FitParameters& prior, FitState* state_out) {
  const forward::Stone& cad = *context.cad;
  const ReconstructOptions& options = *context.options;
  ProblemSetup& setup = *context.setup;
  FitState& state = *state_out;
  FitParameters& parameters = state.parameters;
  const std::vector<double>& flux_scales = state.flux_scales;
  const CutModel* cut = setup.cut;
  const std::function<void(const std::string&)>& progress = context.progress;
  HeldParameters held;
  FitCovariance& covariance = held.covariance;
  CutCovariance& cut_covariance = held.cut_covariance;
  std::set<int>& held_cut_values = held.held_cut_values;
  setup.distances_free = true;
  setup.log10_flux_scales = flux_scales;
  if (cut) {
    solve_cut(setup, *cut, matched, {}, &state.cut_values, &parameters, &cut_covariance);
    held_cut_values = undetermined_cut_values(*cut, cut_covariance, options);
    if (!held_cut_values.empty()) {
      for (int v : held_cut_values) state.cut_values[v] = cut->cad_values[v];
      const SolveOutcome outcome = solve_cut(setup, *cut, matched, held_cut_values,
                                             &state.cut_values, &parameters, &cut_covariance);
      context.result->solver_iterations += outcome.iterations;
      progress("held " + std::to_string(held_cut_values.size()) +
               " cut parameters the photos do not determine at their CAD value");
    }
    covariance = cut_covariance.facets;
  } else {
    solve(setup, matched, &parameters, &covariance);
    setup.held = undetermined_facets(covariance, cad.facets.size(), options);
  }
  if (!setup.held.empty()) {
    reset_held_to_prior(setup.held, prior, &parameters);
    const SolveOutcome outcome = solve(setup, matched, &parameters, &covariance);
    context.result->solver_iterations += outcome.iterations;
    progress("held " + std::to_string(setup.held.size()) +
             " parameter blocks the photos do not determine at their CAD value: " +
             held_blocks(cad, setup.held));
  }
  return held;
}

void hold_unconfirmed_normals(const PassContext& context, const std::vector<MatchedTrace>& matched,
                              const FitParameters& prior, FitState* state_out,
                              FitCovariance* covariance, RoundMatches* final_round) {
  const forward::Stone& cad = *context.cad;
  const std::vector<PhotoObservation>& photos = *context.photos;
  const ReconstructOptions& options = *context.options;
  ProblemSetup& setup = *context.setup;
  FitState& state = *state_out;
  FitParameters& parameters = state.parameters;
  const std::vector<double>& flux_scales = state.flux_scales;
  const double final_gate_px = options.gate_schedule_px.back();
  const std::function<void(const std::string&)>& progress = context.progress;
  const std::set<int> unconfirmed =
      unconfirmed_normals(final_round->matched, photos, state, setup.held, cad.facets.size());
  if (!unconfirmed.empty()) {
    setup.held.normals.insert(unconfirmed.begin(), unconfirmed.end());
    reset_held_to_prior(setup.held, prior, &parameters);
    const SolveOutcome outcome =
        solve(setup, avoiding(matched, unconfirmed), &parameters, covariance);
    context.result->solver_iterations += outcome.iterations;
    progress("held " + std::to_string(unconfirmed.size()) +
             " facet normals the final match does not confirm (no trace, or one whose flux "
             "disagrees) at their CAD value");
    *final_round = match_beams(simulate(cad, parameters, photos, options, state.flux_sigmas),
                               photos, final_gate_px, false, state.flux_weight, flux_scales);
  }
}

}  // namespace facetlab::inverse
