#include "inverse/round_matching.h"

#include <cmath>
#include <set>
#include <string>
#include <tuple>

#include "inverse/distance_slopes.h"
#include "inverse/laser_tilt.h"
#include "inverse/trace_cost.h"

namespace facetlab::inverse {
namespace {

// The finite-difference step of the distance slopes: small against the 20-50 um a cut's
// distances are off, large against the tracer's rounding.
constexpr double kDistanceStepMm = 2e-3;

std::vector<PredictedTrace> as_predicted_traces(const std::vector<PredictedBeam>& beams) {
  std::vector<PredictedTrace> traces;
  traces.reserve(beams.size());
  for (const PredictedBeam& beam : beams) {
    PredictedTrace trace;
    trace.pixel = beam.pixel;
    trace.flux_w = beam.flux_w;
    trace.log10_flux_sigma = beam.log10_flux_sigma;
    trace.protrusion_angles_rad = beam.protrusion_angles_rad;
    traces.push_back(trace);
  }
  return traces;
}

PredictionOptions prediction_options(const ReconstructOptions& options) {
  PredictionOptions prediction;
  prediction.limits = options.trace_limits;
  prediction.min_flux_rel = options.min_predicted_flux_rel;
  prediction.protrusions = options.predict_protrusions;
  return prediction;
}

}  // namespace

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

RoundMatches match_beams(const std::vector<std::vector<PredictedBeam>>& beams,
                         const std::vector<PhotoObservation>& photos, double gate_px,
                         bool displacement_model, double flux_weight,
                         const std::vector<double>& flux_scales, const BeamSelection* selection) {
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

bool same_matches(const std::vector<MatchedTrace>& a, const std::vector<MatchedTrace>& b) {
  if (a.size() != b.size()) return false;
  std::set<std::tuple<int, std::vector<int>, std::string, int>> keys;
  for (const MatchedTrace& m : a) keys.insert({m.photo, m.beam.path, m.beam.events, m.detected});
  for (const MatchedTrace& m : b)
    if (!keys.count({m.photo, m.beam.path, m.beam.events, m.detected})) return false;
  return true;
}

}  // namespace facetlab::inverse
