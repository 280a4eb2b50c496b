#include "inverse/reconstruct.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <set>

#include "inverse/cut_fit.h"
#include "inverse/cut_model.h"
#include "inverse/distance_slopes.h"
#include "inverse/facet_search.h"
#include "inverse/fit_covariance.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/fit_results.h"
#include "inverse/flux_agreement.h"
#include "inverse/gauge.h"
#include "inverse/laser_tilt.h"
#include "inverse/match_costs.h"
#include "inverse/prediction.h"
#include "inverse/trace_cost.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// The finite-difference step of the distance slopes: small against the 20-50 um a cut's
// distances are off, large against the tracer's rounding.
constexpr double kDistanceStepMm = 2e-3;
// Rounds with the distances free (and the beams' distance slopes), after the matching
// rounds have settled with the distances held. Two: the slopes of slivers are linear only
// over a few um, and a brilliant whose one round ended before its fit converged kept its
// residuals at twice their noise (docs/reconstruction.md, Rounds).
constexpr int kDistanceRounds = 2;
// The cut stage's final gate (cut+facets): a brilliant's facets off by 0.1 deg on their own
// move its deep traces by several pixels from where any cut puts them; with the usual 3 px
// the cut stage matched 78-130 of ~530 traces and landed 0.3-0.5 deg off, with 10 px
// 323-355 and 0.15-0.21 deg (docs/reconstruction.md).
constexpr double kCutStageGatePx = 10.0;

struct RoundMatches {
  std::vector<MatchedTrace> matched;
  int unmatched_predicted = 0;
  int unmatched_detected = 0;
  std::vector<std::vector<PredictedBeam>> predicted;  // per photo
  std::vector<double> log10_flux_scales;              // per photo, from the matched pairs
};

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

std::vector<PredictedTrace> as_predicted_traces(const std::vector<PredictedBeam>& beams) {
  std::vector<PredictedTrace> traces;
  traces.reserve(beams.size());
  for (const PredictedBeam& beam : beams) {
    PredictedTrace trace;
    trace.pixel = beam.pixel;
    trace.flux_w = beam.flux_w;
    trace.log10_flux_sigma = beam.log10_flux_sigma;
    traces.push_back(trace);
  }
  return traces;
}

PredictionOptions prediction_options(const ReconstructOptions& options) {
  PredictionOptions prediction;
  prediction.limits = options.trace_limits;
  prediction.min_flux_rel = options.min_predicted_flux_rel;
  return prediction;
}

// Simulates every photo with the current parameters: its predicted traces, brightest first,
// with the flux sigmas of their paths.
std::vector<std::vector<PredictedBeam>> simulate(const forward::Stone& cad,
                                                 const FitParameters& parameters,
                                                 const std::vector<PhotoObservation>& photos,
                                                 const ReconstructOptions& options,
                                                 const FluxSigmasByPath& flux_sigmas) {
  const forward::Stone stone = stone_from_parameters(cad, parameters);
  std::vector<std::vector<PredictedBeam>> predicted;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    const PhotoObservation& photo = photos[p];
    const forward::StonePose pose = photo_pose(photo.rig, photo.turn_deg, parameters.seats[p]);
    predicted.push_back(predict_traces_with_laser_tilt(
        stone, pose, photo.rig, parameters.laser_tilts_rad[p], prediction_options(options)));
  }
  carry_flux_sigmas(flux_sigmas, &predicted);
  return predicted;
}

// Gives every beam its distance slopes (inverse/distance_slopes.h), one prediction per
// facet and photo, and the flux sigma they give it.
void attach_distance_slopes(const forward::Stone& cad, const FitParameters& parameters,
                            const std::vector<PhotoObservation>& photos,
                            const ReconstructOptions& options,
                            std::vector<std::vector<PredictedBeam>>* beams) {
  for (std::size_t p = 0; p < photos.size(); ++p) {
    add_distance_slopes(cad, parameters, photos[p], static_cast<int>(p),
                        prediction_options(options), kDistanceStepMm, &(*beams)[p]);
    for (PredictedBeam& beam : (*beams)[p])
      beam.log10_flux_sigma = distance_flux_sigma(beam, options.flux_distance_sigma_mm);
  }
}

// The beams a round fits: paths of at most max_events events, the brightest max_count of
// those per photo. Every predicted beam still takes part in the matching: a detection that
// belongs to a beam the round does not fit must not be taken by another beam whose own
// detection is missing, and a brilliant's traces crowd closely enough for that to happen
// in one match out of five.
struct BeamSelection {
  int max_events = 1 << 20;
  std::vector<double> min_flux_w;  // per photo
  bool fits(int photo, const PredictedBeam& beam) const {
    return static_cast<int>(beam.events.size()) <= max_events && beam.flux_w >= min_flux_w[photo];
  }
};

BeamSelection select_beams(const std::vector<std::vector<PredictedBeam>>& predicted, int max_events,
                           int max_count) {
  BeamSelection selection;
  selection.max_events = max_events;
  for (const auto& beams : predicted) {
    int kept = 0;
    double min_flux_w = 0.0;
    for (const PredictedBeam& b : beams) {  // brightest first
      if (kept >= max_count) break;
      if (static_cast<int>(b.events.size()) > max_events) continue;
      ++kept;
      min_flux_w = b.flux_w;
    }
    selection.min_flux_w.push_back(min_flux_w);
  }
  return selection;
}

// Moves each beam's predicted pixel to where the current parameters put it, along its
// fixed path (no re-simulation: cheap, and exact up to the frozen correction). A beam
// whose path the parameters no longer allow (a refraction turned into total reflection)
// is dropped until the next simulation: its residual could not be evaluated.
void refresh_pixels(const forward::Stone& cad, const FitParameters& parameters,
                    const std::vector<PhotoObservation>& photos,
                    std::vector<std::vector<PredictedBeam>>* beams) {
  FitParameters copy = parameters;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    const PhotoObservation& photo = photos[p];
    const double n_stone = cad.material.refractive_index.at(photo.rig.laser.wavelength_nm);
    std::vector<PredictedBeam> kept;
    for (PredictedBeam& beam : (*beams)[p]) {
      const TracePositionCost cost(&photo.rig, seat_base_rotation(photo.rig, photo.turn_deg), beam,
                                   Eigen::Vector2d::Zero(), 1.0, n_stone);
      const std::vector<double*> blocks =
          position_blocks(cost, blocks_of(&copy), static_cast<int>(p));
      double pixel[2];
      if (!cost(blocks.data(), pixel)) continue;
      beam.pixel = Eigen::Vector2d(pixel[0], pixel[1]);
      kept.push_back(std::move(beam));
    }
    (*beams)[p] = std::move(kept);
  }
}

// Matches every photo's beams to its detections.
// flux_scales holds, per photo, log10(detected / predicted flux) once a pass has matched
// well (empty: the matcher estimates it): an estimate from a wide gate's nearest pairs is
// biased by wrong pairs, and a wrong scale makes every flux look wrong.
RoundMatches match_beams(const std::vector<std::vector<PredictedBeam>>& beams,
                         const std::vector<PhotoObservation>& photos, double gate_px,
                         bool displacement_model, double flux_weight,
                         const std::vector<double>& flux_scales,
                         const BeamSelection* selection = nullptr) {
  RoundMatches round;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    MatchOptions match_options;
    match_options.gate_px = gate_px;
    match_options.use_displacement_model = displacement_model;
    match_options.flux_weight = flux_weight;
    if (p < flux_scales.size()) match_options.log10_flux_scale = flux_scales[p];
    const MatchResult match =
        match_traces(as_predicted_traces(beams[p]), photos[p].detected, match_options);
    for (const TraceMatch& m : match.matches) {
      const PredictedBeam& beam = beams[p][m.predicted];
      if (selection && !selection->fits(static_cast<int>(p), beam)) continue;

      round.matched.push_back({static_cast<int>(p), beam, m.detected});
    }
    round.unmatched_predicted += static_cast<int>(match.unmatched_predicted.size());
    round.unmatched_detected += static_cast<int>(match.unmatched_detected.size());
    round.predicted.push_back(beams[p]);
    round.log10_flux_scales.push_back(matched_flux_scale(beams[p], photos[p], match));
  }
  return round;
}

double rms_px(const std::vector<MatchedTrace>& matched,
              const std::vector<PhotoObservation>& photos) {
  if (matched.empty()) return 0.0;
  double sum = 0.0;
  for (const MatchedTrace& m : matched)
    sum += (m.beam.pixel - photos[m.photo].detected[m.detected].pixel).squaredNorm();
  return std::sqrt(sum / matched.size());
}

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

// The CAD stone's error on the traces finally matched: their paths as the CAD predicted
// them (paths the CAD does not produce are left out).
double cad_rms_px(const std::vector<MatchedTrace>& matched,
                  const std::vector<std::vector<PredictedBeam>>& cad_prediction,
                  const std::vector<PhotoObservation>& photos) {
  std::map<std::tuple<int, std::vector<int>, std::string>, Eigen::Vector2d> cad_pixel;
  for (std::size_t p = 0; p < cad_prediction.size(); ++p)
    for (const PredictedBeam& b : cad_prediction[p])
      cad_pixel[{static_cast<int>(p), b.path, b.events}] = b.pixel;
  double sum = 0.0;
  int count = 0;
  for (const MatchedTrace& m : matched) {
    const auto it = cad_pixel.find({m.photo, m.beam.path, m.beam.events});
    if (it == cad_pixel.end()) continue;
    sum += (it->second - photos[m.photo].detected[m.detected].pixel).squaredNorm();
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// Same matched pairs (photo, path, detection) as the previous round.
bool same_matches(const std::vector<MatchedTrace>& a, const std::vector<MatchedTrace>& b) {
  if (a.size() != b.size()) return false;
  std::set<std::tuple<int, std::vector<int>, std::string, int>> keys;
  for (const MatchedTrace& m : a) keys.insert({m.photo, m.beam.path, m.beam.events, m.detected});
  for (const MatchedTrace& m : b)
    if (!keys.count({m.photo, m.beam.path, m.beam.events, m.detected})) return false;
  return true;
}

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

std::vector<Eigen::Vector2d> pixels_of(const std::vector<PredictedBeam>& beams) {
  std::vector<Eigen::Vector2d> pixels;
  for (const PredictedBeam& b : beams) pixels.push_back(b.pixel);
  return pixels;
}

struct FitState {
  FitParameters parameters;
  std::vector<double> coarse_values;  // the coarse passes' tier model's
  std::vector<double> cut_values;     // the cut model's (inverse/cut_model.h)
  std::vector<double> flux_scales;    // per photo; empty until a pass after the first matched
  double flux_weight = 0.0;           // of the matching, per decade^2 (supported_flux_weight)
  FluxSigmasByPath flux_sigmas;       // from the last distance slopes; empty before
};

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

struct PassContext {
  ProblemSetup* setup;
  const forward::Stone* cad;
  const std::vector<PhotoObservation>* photos;
  const ReconstructOptions* options;
  ReconstructResult* result;
  std::function<void(const std::string&)> progress;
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
      throw InputError("reconstruct: no predicted trace matches a detected one within " +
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
    throw InputError(
        "reconstruct: no predicted trace matches a detected one: is the rig or the "
        "stone the right one?");
  *state = std::move(best_state);
  return best_matches;
}

// The rounds, the held parameters and the report of one fit with the options' model, from
// `start`: the CAD's values, or the cut stage's of cut+facets. The facets' prior is centred
// on `start` with the CAD tolerances as its spread (the tolerance says how far a facet
// strays from its cut), and a facet the photos do not determine is held there; the seats'
// prior stays centred on the nominal seat.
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
  const FitParameters cad_values = initial_parameters(cad, static_cast<int>(photos.size()));
  std::optional<CutModel> cut;
  if (options.model == StoneModel::kCut) cut = cut_model_of(cad, options);
  if (options.model == StoneModel::kTiers) cut = tier_model_of(cad, options);
  // The coarse first passes' tier model (only with free facets, and only when asked for).
  std::optional<CutModel> coarse;
  if (options.coarse_passes > 0 && !cut) coarse = tier_model_of(cad, options);
  ProblemSetup setup{
      &photos, &cad, &prior, &options, cut ? &*cut : nullptr, {}, 0.0, coarse ? &*coarse : nullptr,
      false,   {}};

  FitState state{start,
                 coarse ? coarse->cad_values : std::vector<double>{},
                 cut ? cut->cad_values : std::vector<double>{},
                 {},
                 options.match_flux_weight,
                 {}};
  RoundMatches matches;
  std::vector<std::vector<PredictedBeam>> cad_prediction;
  std::vector<MatchedTrace> previous;
  const double final_gate_px = options.gate_schedule_px.back();
  const PassContext context{&setup, &cad, &photos, &options, &result, progress};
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
    result.rounds = round + 1;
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
  FitParameters& parameters = state.parameters;
  const std::vector<double>& flux_scales = state.flux_scales;

  // Which parameters the photos determine; the rest go back to the prior and stay there.
  FitCovariance covariance;
  CutCovariance cut_covariance;
  std::set<int> held_cut_values;
  setup.distances_free = true;
  setup.log10_flux_scales = flux_scales;
  if (cut) {
    solve_cut(setup, *cut, matches.matched, {}, &state.cut_values, &parameters, &cut_covariance);
    held_cut_values = undetermined_cut_values(*cut, cut_covariance, options);
    if (!held_cut_values.empty()) {
      for (int v : held_cut_values) state.cut_values[v] = cut->cad_values[v];
      const SolveOutcome outcome = solve_cut(setup, *cut, matches.matched, held_cut_values,
                                             &state.cut_values, &parameters, &cut_covariance);
      result.solver_iterations += outcome.iterations;
      progress("held " + std::to_string(held_cut_values.size()) +
               " cut parameters the photos do not determine at their CAD value");
    }
    covariance = cut_covariance.facets;
  } else {
    solve(setup, matches.matched, &parameters, &covariance);
    setup.held = undetermined_facets(covariance, cad.facets.size(), options);
  }
  if (!setup.held.empty()) {
    reset_held_to_prior(setup.held, prior, &parameters);
    const SolveOutcome outcome = solve(setup, matches.matched, &parameters, &covariance);
    result.solver_iterations += outcome.iterations;
    progress("held " + std::to_string(setup.held.size()) +
             " parameter blocks the photos do not determine at their CAD value: " +
             held_blocks(cad, setup.held));
  }

  // The final state: re-simulated, matched with the last gate, reported.
  RoundMatches final_round =
      match_beams(simulate(cad, parameters, photos, options, state.flux_sigmas), photos,
                  final_gate_px, false, state.flux_weight, flux_scales);
  if (!cut) {
    const std::set<int> unconfirmed =
        unconfirmed_normals(final_round.matched, photos, state, setup.held, cad.facets.size());
    if (!unconfirmed.empty()) {
      setup.held.normals.insert(unconfirmed.begin(), unconfirmed.end());
      reset_held_to_prior(setup.held, prior, &parameters);
      const SolveOutcome outcome =
          solve(setup, avoiding(matches.matched, unconfirmed), &parameters, &covariance);
      result.solver_iterations += outcome.iterations;
      progress("held " + std::to_string(unconfirmed.size()) +
               " facet normals the final match does not confirm (no trace, or one whose flux "
               "disagrees) at their CAD value");
      final_round = match_beams(simulate(cad, parameters, photos, options, state.flux_sigmas),
                                photos, final_gate_px, false, state.flux_weight, flux_scales);
    }
  }
  forward::Stone fitted_stone = stone_from_parameters(cad, parameters);
  for (const MatchedTrace& m : final_round.matched) {
    TraceResidual r;
    r.photo = m.photo;
    r.detected_px = photos[m.photo].detected[m.detected].pixel;
    r.predicted_px = m.beam.pixel;
    r.path = path_names(cad, m.beam.path);
    r.events = m.beam.events;
    result.residuals.push_back(r);
  }
  result.matched = static_cast<int>(final_round.matched.size());
  result.unmatched_predicted = final_round.unmatched_predicted;
  result.unmatched_detected = final_round.unmatched_detected;
  result.rms_px = rms_px(final_round.matched, photos);
  result.rms_cad_px = cad_rms_px(final_round.matched, cad_prediction, photos);

  for (std::size_t p = 0; p < photos.size(); ++p) {
    PhotoTraces traces;
    traces.predicted_cad_px = pixels_of(cad_prediction[p]);
    traces.predicted_fitted_px = pixels_of(final_round.predicted[p]);
    for (const DetectedTrace& d : photos[p].detected) traces.detected_px.push_back(d.pixel);
    traces.image_width_px = photos[p].rig.camera.width_px;
    traces.image_height_px = photos[p].rig.camera.height_px;
    result.photos.push_back(std::move(traces));
    result.fitted_pose.push_back(
        photo_pose(photos[p].rig, photos[p].turn_deg, parameters.seats[p]));
  }

  if (cut) {
    // A cut (or the CAD's tiers) is in its own frame (girdle plane z = 0, axis z): no gauge
    // to choose.
    if (cut->values_are_cut_parameters())
      fitted_stone.cut->parameters = cut->parameters_with(state.cut_values);
    result.fitted = fitted_stone;
    result.parameters =
        cut_value_parameters(*cut, state.cut_values, cut_covariance, held_cut_values);
  } else {
    // Report in the gauge where the fitted stone sits best on the CAD (inverse/gauge.h).
    const GaugeAlignment gauge = align_to_cad(cad, fitted_stone);
    result.fitted = apply_gauge(gauge, fitted_stone);
    for (forward::StonePose& pose : result.fitted_pose) pose = apply_gauge(gauge, pose);
  }
  const FitReportInput report{&cad,        &result.fitted, &result.fitted_pose, &photos,
                              &parameters, &covariance,    &setup.held,         &options};
  const std::vector<FittedParameter> facet_and_seat = fitted_parameters(report);
  result.parameters.insert(result.parameters.end(), facet_and_seat.begin(), facet_and_seat.end());
  result.deviations = facet_deviations(report);  // in the CAD's facet order
  const std::vector<int> traces = traces_per_facet(final_round.matched, cad.facets.size());
  for (std::size_t f = 0; f < traces.size(); ++f) result.deviations[f].matched_traces = traces[f];
  result.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  char line[160];
  std::snprintf(line, sizeof line, "done: %d traces matched, rms %.3f px (CAD %.3f px), %.2f s",
                result.matched, result.rms_px, result.rms_cad_px, result.time_s);
  progress(line);
  return {std::move(result), std::move(parameters)};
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
