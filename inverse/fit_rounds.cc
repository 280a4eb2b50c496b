#include "inverse/fit_rounds.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "inverse/cut_fit.h"
#include "inverse/cut_model.h"
#include "inverse/facet_search.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// Rounds with the distances free (and the beams' distance slopes), after the matching
// rounds have settled with the distances held. Two: the slopes of slivers are linear only
// over a few um, and a brilliant whose one round ended before its fit converged kept its
// residuals at twice their noise (docs/reconstruction.md, Rounds).
constexpr int kDistanceRounds = 2;

struct RoundPlan {
  double gate_px;
  int max_events;
  int max_traces;
};

// Round r of the schedules (each clamped at its last entry).
RoundPlan round_plan(const ReconstructOptions& o, int round) {
  auto at = [round](const auto& v, auto fallback) {
    return v.empty() ? fallback : v[std::min<std::size_t>(round, v.size() - 1)];
  };
  return {at(o.gate_schedule_px, 3.0), at(o.depth_schedule, 1 << 20),
          at(o.count_schedule, 1 << 20)};
}

std::string format_round(int round, int pass, double gate_px, double flux_weight,
                         const RoundMatches& matches, double rms, const SolveOutcome& outcome) {
  char line[256];
  std::snprintf(line, sizeof line,
                "round %d.%d: gate %.1f px, flux weight %.1f, matched %zu (unmatched %d predicted, "
                "%d detected), rms %.3f px before the fit, %d solver iterations",
                round + 1, pass + 1, gate_px, flux_weight, matches.matched.size(),
                matches.unmatched_predicted, matches.unmatched_detected, rms, outcome.iterations);
  return line;
}

// Facets no trace constrains, or locked onto wrong ones, get a direct search
// (inverse/facet_search.h) from the current fit; returns how many moved.
int search_facets(const forward::Stone& cad, const std::vector<PhotoObservation>& photos,
                  const RoundMatches& matches, const ReconstructOptions& options, FitState* state,
                  const std::function<void(const std::string&)>& progress) {
  std::vector<std::vector<PredictedBeam>> beams =  // at the current parameters
      simulate(cad, state->parameters, photos, options, state->flux_sigmas);
  const std::vector<SearchedFacet> searched =
      facets_to_search(cad.facets.size(), matches.matched, beams);
  std::set<int> searched_set;
  for (const SearchedFacet& s : searched) searched_set.insert(s.facet);
  const std::vector<std::vector<int>> free =
      free_detections_for(searched_set, matches.matched, photos);
  FacetSearchOptions search_options;
  search_options.flux_weight = state->flux_weight;
  search_options.log10_flux_scales = state->flux_scales;
  search_options.centroid_sigma_px = options.min_sigma_px;
  int moved = 0;
  for (const SearchedFacet& s : searched) {
    if (beams.empty())
      beams = simulate(cad, state->parameters, photos, options, state->flux_sigmas);
    FacetSearchOptions facet_options = search_options;
    facet_options.min_explained = std::max(search_options.min_explained, s.min_explained);
    const std::optional<FacetSearchResult> found =
        search_facet_normal(cad, state->parameters, s.facet, photos, beams, free, facet_options);
    if (!found) continue;
    state->parameters.normals_in_stone[s.facet] = found->normal_in_stone;
    beams.clear();  // the moved facet changes the other facets' beams
    ++moved;
    char line[240];
    std::snprintf(line, sizeof line,
                  "facet %s (%s): searched, its beams now land on %d free detections, %.2f px "
                  "rms (%d before, %.2f px rms)",
                  cad.facets[s.facet].name.c_str(),
                  s.unseen ? "too few matched traces" : "locked onto wrong traces",
                  found->explained, found->rms_px, found->explained_before, found->rms_before_px);
    progress(line);
  }
  return moved;
}

// The tier model's distance values: held in the coarse passes, as the matching rounds
// hold the free facets' distances (fit_problem.h, ProblemSetup::distances_free).
std::set<int> held_distance_values(const CutModel& tiers) {
  std::set<int> held;
  for (std::size_t v = 0; v < tiers.names.size(); ++v)
    if (tiers.names[v].find(".distance_dev_mm") != std::string::npos)
      held.insert(static_cast<int>(v));
  return held;
}

// How the first pass of a round matches.
struct MatchVariant {
  double gate_px;
  double flux_weight;
  bool displacement_model;
};

// One round's passes: the predictions follow the parameters along their fixed paths and
// are matched again with a tighter gate (x 0.6 per pass), so a wrong first match does not
// stick; each pass ends with a fit.
RoundMatches run_passes(const PassContext& c, int round,
                        std::vector<std::vector<PredictedBeam>> beams,
                        const BeamSelection& selection, const MatchVariant& first,
                        FitState* state) {
  const ReconstructOptions& o = *c.options;
  const double final_gate_px = o.gate_schedule_px.back();
  RoundMatches matches;
  double previous_gate_px = -1.0;
  std::vector<MatchedTrace> previous_matched;
  for (int pass = 0; pass < o.passes_per_round; ++pass) {
    if (pass > 0) refresh_pixels(*c.cad, state->parameters, *c.photos, &beams);
    const double gate_px = std::max(final_gate_px, first.gate_px * std::pow(0.6, pass));
    c.setup->cauchy_scale_px = gate_px <= final_gate_px ? 0.0 : gate_px / o.early_loss_fraction;
    const bool first_pass = pass == 0;
    matches = match_beams(beams, *c.photos, gate_px, first_pass && first.displacement_model,
                          first_pass ? first.flux_weight : state->flux_weight, state->flux_scales,
                          &selection);
    if (matches.matched.empty())
      throw NothingMatched("reconstruct: no predicted trace matches a detected one within " +
                           std::to_string(gate_px) + " px: is the rig or the stone the right one?");
    // The last pass's matches again, with its gate: its fit solved this very problem and
    // ended where this one would start, so the remaining passes would repeat it (on a
    // brilliant, a third of all passes once the gate is at its last value).
    if (gate_px == previous_gate_px && same_matches(matches.matched, previous_matched)) break;
    previous_gate_px = gate_px;
    previous_matched = matches.matched;
    const FitParameters start = state->parameters;
    const std::vector<double> start_coarse = state->coarse_values;
    const std::vector<double> start_cut = state->cut_values;
    const bool coarse = round == 0 && pass < o.coarse_passes && c.setup->coarse;
    c.setup->log10_flux_scales = state->flux_scales;
    SolveOutcome outcome;
    if (c.setup->cut)
      outcome = solve_cut(*c.setup, *c.setup->cut, matches.matched, {}, &state->cut_values,
                          &state->parameters, nullptr);
    else if (coarse)
      outcome = solve_cut(*c.setup, *c.setup->coarse, matches.matched,
                          held_distance_values(*c.setup->coarse), &state->coarse_values,
                          &state->parameters, nullptr);
    else
      outcome = solve(*c.setup, matches.matched, &state->parameters, nullptr);
    if (!outcome.usable) {
      state->parameters = start;
      state->coarse_values = start_coarse;
      state->cut_values = start_cut;
    }
    c.result->solver_iterations += outcome.iterations;
    c.progress(format_round(round, pass, gate_px,
                            first_pass ? first.flux_weight : state->flux_weight, matches,
                            rms_px(matches.matched, *c.photos), outcome));
    // After a fit the matched pairs are the best evidence of the flux scale.
    if (matches.matched.size() >= 10) state->flux_scales = matches.log10_flux_scales;
    state->flux_weight = supported_flux_weight(beams, *c.photos, state->flux_scales,
                                               o.match_flux_weight, state->flux_weight);
  }
  return matches;
}

// How many detections the state explains: beams of the plan re-simulated and matched
// with the final gate.
int explained_traces(const PassContext& c, const FitState& state) {
  const auto beams = simulate(*c.cad, state.parameters, *c.photos, *c.options, state.flux_sigmas);
  return static_cast<int>(match_beams(beams, *c.photos, c.options->gate_schedule_px.back(), false,
                                      state.flux_weight, state.flux_scales)
                              .matched.size());
}

// The first round decides the basin: from the CAD, predictions are tens of pixels off and
// a good share of the first matches is wrong. It is run with a few matching variants; the
// one whose result explains the most detections within the final gate wins (a consensus
// score, as RANSAC's).
RoundMatches best_first_round(const PassContext& c, const RoundPlan& plan,
                              const std::vector<std::vector<PredictedBeam>>& beams,
                              const BeamSelection& selection, FitState* state) {
  const ReconstructOptions& o = *c.options;
  // Flux weights down to 1/16 of the default: a brilliant's predicted fluxes are off by
  // factors of two until the facets are right (supported_flux_weight).
  const std::vector<MatchVariant> variants = {{plan.gate_px, o.match_flux_weight, true},
                                              {plan.gate_px, o.match_flux_weight, false},
                                              {plan.gate_px, 0.25 * o.match_flux_weight, true},
                                              {plan.gate_px, 0.0625 * o.match_flux_weight, true}};
  const int tries = std::clamp(o.first_round_variants, 1, static_cast<int>(variants.size()));
  FitState best_state;
  RoundMatches best_matches;
  int best_score = -1;
  for (int v = 0; v < tries; ++v) {
    FitState trial = *state;
    RoundMatches matches;
    try {
      matches = run_passes(c, 0, beams, selection, variants[v], &trial);
    } catch (const InputError&) {
      continue;  // this variant matched nothing; another may
    }
    const int score = explained_traces(c, trial);
    char line[160];
    std::snprintf(line, sizeof line, "first-round variant %d explains %d traces within %.1f px",
                  v + 1, score, o.gate_schedule_px.back());
    c.progress(line);
    if (score > best_score) {
      best_score = score;
      best_state = std::move(trial);
      best_matches = std::move(matches);
    }
  }
  if (best_score < 0)
    throw NothingMatched(
        "reconstruct: no predicted trace matches a detected one: is the rig or the "
        "stone the right one?");
  *state = std::move(best_state);
  return best_matches;
}

}  // namespace

double largest_step(const FitParameters& a, const FitParameters& b) {
  double step = 0.0;
  for (std::size_t i = 0; i < a.normals_in_stone.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      step = std::max(step, std::abs(a.normals_in_stone[i][k] - b.normals_in_stone[i][k]) *
                                kDegPerRad / 0.01);  // in units of 0.01 deg
    step = std::max(step, std::abs(a.distances_mm[i] - b.distances_mm[i]) / 1e-3);  // of 1 um
  }
  for (std::size_t p = 0; p < a.seats.size(); ++p)
    for (int k = 0; k < 3; ++k) {
      step = std::max(step, std::abs(a.seats[p].rotation_aa[k] - b.seats[p].rotation_aa[k]) *
                                kDegPerRad / 0.01);
      step = std::max(step, std::abs(a.seats[p].offset_mm[k] - b.seats[p].offset_mm[k]) / 1e-3);
    }
  for (std::size_t p = 0; p < a.laser_tilts_rad.size(); ++p)
    for (int k = 0; k < 2; ++k)
      step = std::max(
          step, std::abs(a.laser_tilts_rad[p][k] - b.laser_tilts_rad[p][k]) * kDegPerRad / 0.01);
  return step;
}

RoundsOutcome run_rounds(const PassContext& context, const FitParameters& start,
                         FitState* state_out) {
  const forward::Stone& cad = *context.cad;
  const std::vector<PhotoObservation>& photos = *context.photos;
  const ReconstructOptions& options = *context.options;
  ProblemSetup& setup = *context.setup;
  FitState& state = *state_out;
  const std::function<void(const std::string&)>& progress = context.progress;
  const bool cut = setup.cut != nullptr;
  const FitParameters cad_values = initial_parameters(cad, static_cast<int>(photos.size()));
  RoundsOutcome outcome;
  RoundMatches& matches = outcome.matches;
  std::vector<std::vector<PredictedBeam>>& cad_prediction = outcome.cad_prediction;
  std::vector<MatchedTrace> previous;
  const double final_gate_px = options.gate_schedule_px.back();
  int distance_rounds = 0;
  int matching_rounds_left = options.max_rounds;
  // The facet search (inverse/facet_search.h) runs once the matches first settle, and
  // once more after the distance round: the sliver beams' centroids have then followed the
  // distances, and a small facet's few beams land within the search's 1 px (an upper
  // girdle facet of a brilliant, docs/reconstruction.md). A cut's facets move together:
  // nothing to search alone.
  bool search_settled = !cut, search_with_distances = !cut;
  for (int round = 0;; ++round) {
    const RoundPlan plan = round_plan(options, round);
    std::vector<std::vector<PredictedBeam>> simulated =
        simulate(cad, state.parameters, photos, options, state.flux_sigmas);
    if (setup.distances_free) {
      attach_distance_slopes(cad, state.parameters, photos, options, &simulated);
      state.flux_sigmas = flux_sigmas_by_path(simulated);
    }
    if (round == 0) {
      cad_prediction = largest_step(start, cad_values) == 0.0
                           ? simulated
                           : simulate(cad, cad_values, photos, options, {});
      state.flux_scales = rank_flux_scales(simulated, photos);
    }
    const BeamSelection selection = select_beams(simulated, plan.max_events, plan.max_traces);
    const FitParameters before = state.parameters;
    if (round == 0) {
      matches = best_first_round(context, plan, simulated, selection, &state);
    } else {
      matches = run_passes(context, round, simulated, selection,
                           {plan.gate_px, state.flux_weight, false}, &state);
    }
    context.result->rounds = round + 1;
    const bool settled = plan.gate_px <= final_gate_px && same_matches(matches.matched, previous) &&
                         largest_step(before, state.parameters) < 0.1;
    previous = matches.matched;
    if (setup.distances_free) {
      if (settled || ++distance_rounds >= kDistanceRounds) {
        if (search_with_distances) {
          search_with_distances = false;
          if (search_facets(cad, photos, matches, options, &state, progress) > 0) {
            previous.clear();
            distance_rounds = 0;  // the distance rounds again, to match and fit what moved
            continue;
          }
        }
        break;
      }
    } else if (settled || --matching_rounds_left <= 0) {
      if (search_settled) {
        search_settled = false;
        if (search_facets(cad, photos, matches, options, &state, progress) > 0) {
          previous.clear();
          matching_rounds_left = 2;  // match the found facets' traces and fit them
          continue;
        }
      }
      if (!options.fit_distances) break;
      setup.distances_free = true;
      progress("the matches have settled: the distances are set free");
    }
  }
  return outcome;
}

}  // namespace facetlab::inverse
