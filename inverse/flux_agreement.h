#pragma once

// How predicted fluxes (watts, from the tracer) compare with detected ones (the
// detector's arbitrary unit): the scale between the two, per photo, and how much weight
// flux agreement deserves in the matching.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "inverse/correspondence.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// The median log10(detected / predicted flux) over the matched pairs with both fluxes
// known and the detection not saturated; the matcher's own value when there are none.
double matched_flux_scale(const std::vector<PredictedBeam>& beams, const PhotoObservation& photo,
                          const MatchResult& match);

// A first estimate of log10(detected / predicted flux) per photo that needs no matching:
// the brightest traces of the two lists, rank by rank (the median of the top ranks' log
// ratios). Facet errors reorder traces of similar flux, which barely moves the median.
// Empty when a photo has no flux information (the matcher then estimates it).
std::vector<double> rank_flux_scales(const std::vector<std::vector<PredictedBeam>>& predicted,
                                     const std::vector<PhotoObservation>& photos);

// The flux weight of the matching (per decade^2, inverse/correspondence.h) that the data
// support. Predicted fluxes are only as good as the beam areas, and those depend on the
// facet distances, which trace positions barely determine: on a chaton predicted fluxes
// agree with the photo within ~10 %, on a brilliant (slivers of beams opening and closing
// as distances move by 20 um) within a factor of 1.6 (0.21 decades, median, measured with
// every normal within 0.03 deg). So the weight is 1 / (2.5 sigma)^2, sigma the robust
// spread (1.4826 MAD) of log10(detected / predicted) - scale over the predicted and
// detected traces that are each other's nearest within 1 px: pairs chosen by position
// alone, so that a flux cost has not trimmed the spread. A trace 2.5 sigma off in flux then
// costs what leaving it unmatched costs. At most max_weight; current_weight when fewer
// than 10 such pairs exist (positions are not good enough yet to tell).
double supported_flux_weight(const std::vector<std::vector<PredictedBeam>>& beams,
                             const std::vector<PhotoObservation>& photos,
                             const std::vector<double>& log10_flux_scales, double max_weight,
                             double current_weight);

// How uncertain a beam's predicted flux is (decades) when each facet distance its slopes
// name (inverse/distance_slopes.h) is uncertain by distance_sigma_mm, independently:
// sqrt(sum of (log10_flux_per_mm x distance_sigma_mm)^2). 0 without slopes.
double distance_flux_sigma(const PredictedBeam& beam, double distance_sigma_mm);

// Per photo, the flux sigma of each path (facets and events) that has one. Beams are
// simulated again between the distance slopes' updates (the facet search, the final
// match) without slopes, which cost a prediction per facet; a path's sigma carries over.
using FluxSigmasByPath = std::vector<std::map<std::pair<std::vector<int>, std::string>, double>>;
FluxSigmasByPath flux_sigmas_by_path(const std::vector<std::vector<PredictedBeam>>& beams);

// Gives each beam its path's sigma; a beam whose path has none keeps its own.
void carry_flux_sigmas(const FluxSigmasByPath& sigmas,
                       std::vector<std::vector<PredictedBeam>>* beams);

}  // namespace facetlab::inverse
