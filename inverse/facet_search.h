#pragma once

// A facet that fewer than four matched traces constrain (on a brilliant: an upper girdle
// facet, seen only by a few beams reflected inside five times, whose traces move by tens of
// pixels when it is off by half a degree and so are never matched from the CAD) is searched for
// directly: with the other facets fitted, its beams depend on it alone, so every normal on
// a grid around its current one is scored by how many of its beams land on a detection
// that nothing else explains. The consensus of several traces decides, as in RANSAC; a
// least-squares fit could not start, having nothing matched.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "forward/stone.h"
#include "inverse/fit_parameters.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// A coarse grid, scored with a wide landing radius (a deep beam moves by pixels per 0.05
// deg), then a fine grid around each of the best coarse points, scored with a tight one.
// The tight radius and min_explained make a chance alignment unlikely: free detections
// crowd at ~1 per 300 px^2 in a brilliant's centre, so one beam lands within 1 px of one
// by chance with p ~ 1 %, and three of a facet's ~8 beams at once with p ~ 5e-5 per grid
// point; within 3 px two beams of eight land by chance somewhere on the grid for sure.
struct FacetSearchOptions {
  double max_deg = 1.5;  // how far from the current normal (the CAD prior's 1.5 sigma)
  double coarse_step_deg = 0.05;
  double coarse_landing_px = 3.0;
  int coarse_candidates = 5;
  double fine_step_deg = 0.01;  // around each coarse candidate, +- one coarse step
  double fine_landing_px = 1.0;
  int min_explained = 3;  // at the fine radius; fewer: no evidence, keep the current normal
};

struct FacetSearchResult {
  std::array<double, 3> normal_in_stone{};
  int explained = 0;         // beams landing on free detections at that normal
  int explained_before = 0;  // at the current normal
};

// beams: per photo, the prediction at `parameters`; free_detections: per photo, the
// indices of the detections no beam avoiding `facet` is matched to. nullopt when no normal
// explains at least min_explained detections, or none explains more than the current one.
std::optional<FacetSearchResult> search_facet_normal(
    const forward::Stone& cad, const FitParameters& parameters, int facet,
    const std::vector<PhotoObservation>& photos,
    const std::vector<std::vector<PredictedBeam>>& beams,
    const std::vector<std::vector<int>>& free_detections, const FacetSearchOptions& options);

}  // namespace facetlab::inverse
