#pragma once

// Steps 1-4 of the matcher (inverse/correspondence.h): the displacement from each predicted
// trace to where its detection should be (a global shift by voting, then a local field by
// consensus of neighbours), the flux scale and the residual scale that sets the gate.

#include <Eigen/Core>
#include <vector>

#include "inverse/correspondence.h"
#include "inverse/match_costs.h"
#include "inverse/pixel_grid.h"

namespace facetlab::inverse {

struct TracePair {
  int predicted;
  int detected;
};

// The detected traces and the grid of their pixels.
struct Detections {
  const std::vector<DetectedTrace>& traces;
  PixelGrid grid;
};

std::vector<Eigen::Vector2d> pixels_of(const std::vector<DetectedTrace>& detected);

// Median log10 ratio over pairs with both fluxes known, unsaturated; without any, the
// difference of the median log fluxes.
double estimate_log10_flux_scale(const std::vector<PredictedTrace>& predicted,
                                 const std::vector<DetectedTrace>& detected,
                                 const std::vector<TracePair>& pairs);

// Mutual-best pairs: each one's lowest-cost candidate is the other.
std::vector<TracePair> mutual_best_pairs(const std::vector<PredictedTrace>& predicted,
                                         const Detections& detections,
                                         const std::vector<Eigen::Vector2d>& displacement_px,
                                         double window_px, const CostModel& model);

// Steps 1, 3 and 4 (and 2 when estimate_scale): sets result's global_shift_px,
// displacement_px, residual_sigma_px and local_model_rejected, and the model's flux scale
// and gate (the effective gate of step 5). Needs traces on both sides.
void fit_displacement_model(const std::vector<PredictedTrace>& predicted,
                            const Detections& detections, const MatchOptions& options,
                            bool estimate_scale, CostModel* model, MatchResult* result);

}  // namespace facetlab::inverse
