#include "inverse/correspondence.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "inverse/displacement_model.h"
#include "inverse/gated_assignment.h"
#include "inverse/match_costs.h"
#include "inverse/pixel_grid.h"
#include "util/error.h"

namespace facetlab::inverse {
namespace {

constexpr const char* kWhere = "match_traces";
// The detections' grid (inverse/pixel_grid.h): windows run from ~3 px (the final gate) to
// max_displacement_px (50 px), visiting ~4 to ~80 cells.
constexpr double kDetectionCellPx = 8.0;

// ---- Input checks ----

void require(bool ok, const std::string& place, const std::string& problem) {
  if (!ok) throw InputError(located(kWhere, place, problem));
}

void check_angles(const std::vector<double>& angles_rad, const std::string& place) {
  for (double a : angles_rad) require(std::isfinite(a), place, "protrusion angle is not finite");
}

void check_inputs(const std::vector<PredictedTrace>& predicted,
                  const std::vector<DetectedTrace>& detected, const MatchOptions& o) {
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    const std::string place = "predicted trace " + std::to_string(i);
    require(predicted[i].pixel.allFinite(), place, "pixel is not finite");
    require(std::isfinite(predicted[i].flux_w), place, "flux_w is not finite");
    require(std::isfinite(predicted[i].log10_flux_sigma) && predicted[i].log10_flux_sigma >= 0,
            place, "log10_flux_sigma must be finite and >= 0");
    check_angles(predicted[i].protrusion_angles_rad, place);
  }
  for (std::size_t j = 0; j < detected.size(); ++j) {
    const std::string place = "detected trace " + std::to_string(j);
    require(detected[j].pixel.allFinite(), place, "pixel is not finite");
    require(std::isfinite(detected[j].flux), place, "flux is not finite");
    require(std::isfinite(detected[j].sigma_px) && detected[j].sigma_px >= 0, place,
            "sigma_px must be finite and >= 0");
    check_angles(detected[j].protrusion_angles_rad, place);
  }
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  auto non_negative = [](double x) { return std::isfinite(x) && x >= 0; };
  require(positive(o.gate_px), "options", "gate_px must be finite and > 0");
  require(non_negative(o.flux_weight), "options", "flux_weight must be finite and >= 0");
  require(non_negative(o.protrusion_weight), "options",
          "protrusion_weight must be finite and >= 0");
  require(o.neighbours >= 0, "options", "neighbours must be >= 0");
  require(positive(o.max_displacement_px) && o.max_displacement_px <= 1e4, "options",
          "max_displacement_px must be in (0, 1e4]");
  require(positive(o.local_search_px), "options", "local_search_px must be finite and > 0");
  require(positive(o.consensus_tolerance_px), "options",
          "consensus_tolerance_px must be finite and > 0");
  require(positive(o.residual_gate_sigmas), "options",
          "residual_gate_sigmas must be finite and > 0");
  require(positive(o.min_residual_sigma_px), "options",
          "min_residual_sigma_px must be finite and > 0");
  require(positive(o.rank_sigma), "options", "rank_sigma must be finite and > 0");
  require(positive(o.max_model_sigma_px), "options", "max_model_sigma_px must be finite and > 0");
  require(!o.log10_flux_scale || std::isfinite(*o.log10_flux_scale), "options",
          "log10_flux_scale is not finite");
}

}  // namespace

MatchResult match_traces(const std::vector<PredictedTrace>& predicted,
                         const std::vector<DetectedTrace>& detected, const MatchOptions& options) {
  check_inputs(predicted, detected, options);
  const int n = static_cast<int>(predicted.size());
  const int m = static_cast<int>(detected.size());
  MatchResult result;
  result.displacement_px.assign(n, Eigen::Vector2d::Zero());
  const Detections detections{detected, PixelGrid(pixels_of(detected), kDetectionCellPx)};

  CostModel model;
  model.flux_weight = options.flux_weight;
  model.protrusion_weight = options.protrusion_weight;
  model.gate_px = options.gate_px;
  const bool estimate_scale = !options.log10_flux_scale.has_value();
  model.log10_flux_scale = options.log10_flux_scale.value_or(0);

  if (n > 0 && m > 0 && options.use_displacement_model) {
    fit_displacement_model(predicted, detections, options, estimate_scale, &model, &result);
  } else if (n > 0 && m > 0 && estimate_scale) {
    // No displacement model: the flux scale from the mutual-best pairs within the gate.
    model.log10_flux_scale = estimate_log10_flux_scale(
        predicted, detected,
        mutual_best_pairs(predicted, detections, result.displacement_px, options.gate_px, model));
  }
  result.log10_flux_scale = model.log10_flux_scale;
  result.effective_gate_px = model.gate_px;

  // Step 5: every pair within the gate that beats leaving both unmatched is an edge.
  std::vector<TraceEdge> edges;
  std::vector<int> near;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d expected = predicted[i].pixel + result.displacement_px[i];
    detections.grid.within(expected, model.gate_px, &near);
    for (int j : near) {
      const double residual2 = (detected[j].pixel - expected).squaredNorm();
      const double cost = pair_cost(predicted[i], detected[j], std::sqrt(residual2), model);
      if (cost < 1) edges.push_back({i, j, cost});
    }
  }
  result.matches = assign_gated_pairs(edges, n, m);
  std::sort(result.matches.begin(), result.matches.end(),
            [](const TraceMatch& a, const TraceMatch& b) { return a.predicted < b.predicted; });

  std::vector<bool> predicted_used(n, false), detected_used(m, false);
  for (TraceMatch& match : result.matches) {
    match.distance_px = (detected[match.detected].pixel - predicted[match.predicted].pixel -
                         result.displacement_px[match.predicted])
                            .norm();
    predicted_used[match.predicted] = detected_used[match.detected] = true;
  }
  for (int i = 0; i < n; ++i)
    if (!predicted_used[i]) result.unmatched_predicted.push_back(i);
  for (int j = 0; j < m; ++j)
    if (!detected_used[j]) result.unmatched_detected.push_back(j);
  return result;
}

}  // namespace facetlab::inverse
