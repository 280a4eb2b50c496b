#pragma once

// One round's simulation and matching (inverse/reconstruct.h): every photo simulated with the
// current parameters, the beams moved along their fixed paths between simulations, and
// matched to the photo's detections.

#include <Eigen/Core>
#include <vector>

#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/flux_agreement.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// One match of every photo: the matched pairs, what stayed unmatched, and the beams matched.
struct RoundMatches {
  std::vector<MatchedTrace> matched;
  int unmatched_predicted = 0;
  int unmatched_detected = 0;
  std::vector<std::vector<PredictedBeam>> predicted;  // per photo
  std::vector<double> log10_flux_scales;              // per photo, from the matched pairs
};

// Simulates every photo with the current parameters: its predicted traces, brightest first,
// with the flux sigmas of their paths.
std::vector<std::vector<PredictedBeam>> simulate(const forward::Stone& cad,
                                                 const FitParameters& parameters,
                                                 const std::vector<PhotoObservation>& photos,
                                                 const ReconstructOptions& options,
                                                 const FluxSigmasByPath& flux_sigmas);

// Gives every beam its distance slopes (inverse/distance_slopes.h), one prediction per
// facet and photo, and the flux sigma they give it.
void attach_distance_slopes(const forward::Stone& cad, const FitParameters& parameters,
                            const std::vector<PhotoObservation>& photos,
                            const ReconstructOptions& options,
                            std::vector<std::vector<PredictedBeam>>* beams);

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

// The selection of each photo's brightest max_count beams of at most max_events events.
BeamSelection select_beams(const std::vector<std::vector<PredictedBeam>>& predicted, int max_events,
                           int max_count);

// Moves each beam's predicted pixel to where the current parameters put it, along its
// fixed path (no re-simulation: cheap, and exact up to the frozen correction). A beam
// whose path the parameters no longer allow (a refraction turned into total reflection)
// is dropped until the next simulation: its residual could not be evaluated.
void refresh_pixels(const forward::Stone& cad, const FitParameters& parameters,
                    const std::vector<PhotoObservation>& photos,
                    std::vector<std::vector<PredictedBeam>>* beams);

// Matches every photo's beams to its detections.
// flux_scales holds, per photo, log10(detected / predicted flux) once a pass has matched
// well (empty: the matcher estimates it): an estimate from a wide gate's nearest pairs is
// biased by wrong pairs, and a wrong scale makes every flux look wrong.
// With a selection, only the matches of beams it fits are kept.
RoundMatches match_beams(const std::vector<std::vector<PredictedBeam>>& beams,
                         const std::vector<PhotoObservation>& photos, double gate_px,
                         bool displacement_model, double flux_weight,
                         const std::vector<double>& flux_scales,
                         const BeamSelection* selection = nullptr);

// The rms distance (px) between the matched beams' pixels and their detections.
double rms_px(const std::vector<MatchedTrace>& matched,
              const std::vector<PhotoObservation>& photos);

// Same matched pairs (photo, path, detection) as the previous round.
bool same_matches(const std::vector<MatchedTrace>& a, const std::vector<MatchedTrace>& b);

}  // namespace facetlab::inverse
