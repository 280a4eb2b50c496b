#pragma once

// The cost of pairing a predicted trace with a detected one (inverse/correspondence.h, step
// 5), in units where leaving both unmatched costs 1 (the gate cost):
//   (residual / gate)^2 + flux + protrusion_weight * dangle^2.
// The flux term is also what the facet search and the fit's final check weigh a beam's
// flux with (inverse/facet_search.h, inverse/held_parameters.h).

#include <vector>

#include "inverse/correspondence.h"

namespace facetlab::inverse {

// The flux term of a pair, in decades: log10(detected / predicted flux) -
// log10_flux_scale, one-sided for a saturated detection (its flux is a lower bound, so only
// a detection brighter than predicted disagrees); 0 when either flux is unknown (<= 0).
double flux_disagreement_decades(double predicted_flux_w, const DetectedTrace& d,
                                 double log10_flux_scale);

// The flux cost of a pair, in the matcher's units, for fluxes that disagree by dlog10 =
// flux_disagreement_decades(predicted_flux_w, d, log10_flux_scale) decades.
// flux_weight is 1 / (2.5 sigma)^2 for a spread of sigma decades between predicted and
// detected fluxes (inverse/flux_agreement.h); a prediction whose own flux is uncertain by
// log10_flux_sigma widens it to s^2 = sigma^2 + log10_flux_sigma^2. The cost is the
// negative log-likelihood of dlog10 under N(0, s^2), less that of an exact prediction at
// no disagreement, scaled so that an exact prediction costs flux_weight dlog10^2:
//   dlog10^2 / (2.5 s)^2 + ln(s^2 / sigma^2) / 2.5^2.
// The second term is what a broad prediction pays for explaining less: without it a
// sliver beam whose flux the distances move by decades would take any detection near it
// from a beam whose flux agrees (docs/reconstruction.md). 0 when flux_weight is 0 or
// either flux is unknown (<= 0).
double pair_flux_cost(double flux_weight, double predicted_flux_w, double log10_flux_sigma,
                      const DetectedTrace& d, double log10_flux_scale);

// Everything the cost of one pair needs besides the two traces.
struct CostModel {
  double gate_px = 1;
  double log10_flux_scale = 0;
  double flux_weight = 0;
  double protrusion_weight = 0;
};

// Mean distance (rad) of each angle to the nearest on the other side, both ways, angles
// compared modulo 2 pi; 0 unless both sides have protrusions.
double protrusion_disagreement_rad(const std::vector<double>& a, const std::vector<double>& b);

// The pair's flux term: pair_flux_cost with the model's weight and scale.
double flux_cost(const PredictedTrace& p, const DetectedTrace& d, const CostModel& m);

// The whole cost of a pair whose detection lies residual_px from where the displacement
// model expects it.
double pair_cost(const PredictedTrace& p, const DetectedTrace& d, double residual_px,
                 const CostModel& m);

}  // namespace facetlab::inverse
