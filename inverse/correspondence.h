#pragma once

// Correspondence between predicted and detected traces (thesis ch. 4.4, 8): which
// detected spot on the photo is which simulated exit beam. The fit alternates
//   simulate -> predicted traces (pixels) -> match_traces -> Ceres fit -> re-simulate ->
//   match_traces with a tighter gate,
// so the matcher must work on the first round, where the CAD facets (0.5 deg off) and the
// stone's tilt put predictions up to ~30 px from their detections, while traces in a
// cluster are only 10-20 px apart. Nearest-distance matching then swaps neighbours; but
// the displacement is coherent (a global shift plus a smooth local field), which the
// topology of neighbouring traces reveals. The algorithm:
//
// 1. Global shift by voting. Every pair within max_displacement_px votes for its
//    displacement (detected - predicted), weighted by how well the two flux ranks agree
//    (ranks, because predicted watts and detected DN are in different units) and
//    normalised per predicted trace, so a dense cluster cannot outvote the isolated traces.
//    The densest disc of votes (kernel density on a 1 px grid, then mean shift with a
//    shrinking disc) is the shift: true pairs pile up there, wrong ones scatter.
// 2. Flux scale. Mutual-best pairs under that shift give the median log10 ratio of
//    detected to predicted flux; from here on fluxes are compared as log ratios minus it.
// 3. Local displacement, four Jacobi sweeps with a window halving from local_search_px:
//    each predicted trace collects its candidates around its current estimate; its new
//    estimate is the mode (largest weighted support within the agreement tolerance, then
//    their weighted mean) of the candidate displacements of itself and its `neighbours`
//    nearest predicted traces. A mode and not a mean: with 30 % missing and 30 % spurious
//    traces many candidates are wrong, but only the true ones agree with each other. A
//    trace whose own detection is missing still gets its neighbours' displacement, and then
//    finds nothing where it should be.
// 4. Residual scale, after every sweep: the spread of the mutual-best residuals (from
//    their 90th percentile, since model errors are heavy-tailed). The agreement tolerance
//    (>= 2.5 sigma) and the window (>= 5 sigma) follow it, so noisy data still agree; the
//    final effective gate is min(gate_px, residual_gate_sigmas * sigma), so a spurious spot
//    a few pixels off is not taken when the model explains true pairs to a fraction of a
//    pixel. A residual sigma above max_model_sigma_px means displacements are not coherent
//    between neighbours (each facet path off on its own): the local model is then dropped
//    (local_model_rejected) and only the global shift is kept.
// 5. Global assignment (dlib's Hungarian solver) on the residuals after the displacement
//    model. Cost of a pair, in units where leaving a predicted and a detected trace both
//    unmatched costs 1 (the gate cost):
//      (residual / effective_gate)^2 + flux + protrusion_weight * dangle^2
//    flux = pair_flux_cost(flux_weight, the prediction's flux and log10_flux_sigma, the
//    detection, scale), flux_weight * dlog10^2 for a prediction whose flux is exact.
//    dlog10 = log10(detected / predicted flux) - log10_flux_scale, one-sided (only
//    positive values count) for a saturated detection, whose flux is a lower bound; no
//    flux term when either flux is <= 0. dangle (rad) = mean distance of each protrusion
//    angle to the nearest one on the other side, both ways; only when both have angles.
//    Squared distances because a common residual offset then cannot favour a permutation
//    of a cluster over the true assignment (the cross terms cancel). Every trace gets a
//    dummy partner at cost 1/2, so a pair is taken only if it beats leaving both
//    unmatched; pairs costing >= 1 can never be in an optimum and are dropped, which
//    splits the problem into small independent components, each solved exactly.
//
// Where the assumption fails: on the chaton of the reconstruct tests (17 facets each off by
// up to 0.5 deg on its own), a trace's displacement differs from its nearest neighbour's by
// ~30 px (median), as much as the displacement itself; step 4 then rejects the local model
// and about 60 % of the first round's matches are right, so the first fit must be robust
// (or start from a pose fit) and the re-matching does the rest.
//
// use_displacement_model = false skips 1, 3 and 4: plain gated optimal assignment on the
// raw distances (the exact problem the tests compare against brute force).
//
// Steps 1-4 are inverse/displacement_model.h, step 5 inverse/gated_assignment.h, and the
// pair costs inverse/match_costs.h.

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace facetlab::inverse {

struct PredictedTrace {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double flux_w = 0;  // <= 0: unknown, no flux term
  // The prediction's own flux uncertainty (decades, >= 0), beyond the spread that
  // MatchOptions::flux_weight stands for: a beam whose flux the facet distances move
  // steeply (a sliver) is judged more leniently (pair_flux_cost).
  double log10_flux_sigma = 0;
  std::vector<double> protrusion_angles_rad;  // in the image, from +u toward +v; may be empty
};

struct DetectedTrace {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double sigma_px = 0;  // centroid uncertainty (not used by the cost: model errors dominate)
  double flux = 0;      // any linear unit; <= 0: unknown, no flux term
  bool saturated = false;
  std::vector<double> protrusion_angles_rad;
};

struct MatchOptions {
  double gate_px = 40;  // max distance after the displacement model is applied
  // Cost per decade^2 of flux disagreement: 0.25 means a pair whose fluxes disagree by
  // 2 decades (beyond any model error) costs as much as leaving it unmatched.
  double flux_weight = 0.25;
  // Cost per rad^2 of mean protrusion-angle disagreement: 90 deg off costs about 1.
  double protrusion_weight = 0.4;
  int neighbours = 6;  // predicted neighbours voting on a local displacement; 0: global only
  bool use_displacement_model = true;
  double max_displacement_px = 50;     // largest raw displacement the global vote considers
  double local_search_px = 25;         // first window around the global shift
  double consensus_tolerance_px = 2;   // displacements within this agree
  double residual_gate_sigmas = 6;     // effective gate in residual sigmas (per axis)
  double min_residual_sigma_px = 0.5;  // floor of the residual scale
  double max_model_sigma_px = 4;       // a local model leaving more is rejected
  double rank_sigma = 0.15;            // flux-rank (quantile) agreement width for the vote
  // log10(detected flux / predicted flux) when known (e.g. from the previous fit);
  // estimated from the data otherwise.
  std::optional<double> log10_flux_scale;
};

struct TraceMatch {
  int predicted = -1;
  int detected = -1;
  double distance_px = 0;  // residual after the displacement model
  double cost = 0;         // in units of the gate cost (leaving both unmatched = 1)
};

struct MatchResult {
  std::vector<TraceMatch> matches;  // sorted by predicted index
  std::vector<int> unmatched_predicted;
  std::vector<int> unmatched_detected;
  Eigen::Vector2d global_shift_px = Eigen::Vector2d::Zero();
  // Per predicted trace: the modelled displacement, detected - predicted (zero without
  // the model). distance_px = |detected - predicted - displacement_px|.
  std::vector<Eigen::Vector2d> displacement_px;
  double log10_flux_scale = 0;   // used (given or estimated)
  double residual_sigma_px = 0;  // per axis; 0 when not estimated
  double effective_gate_px = 0;
  bool local_model_rejected = false;
};

// Throws InputError on non-finite pixels, fluxes, sigmas or angles, negative sigma_px or
// log10_flux_sigma, or invalid options.
MatchResult match_traces(const std::vector<PredictedTrace>& predicted,
                         const std::vector<DetectedTrace>& detected,
                         const MatchOptions& options = {});

}  // namespace facetlab::inverse
