#pragma once

// How facet distances move each predicted trace's energy centroid and flux, beyond what
// its central ray shows: by finite differences of the whole prediction, one facet at a
// time. Trace positions barely depend on distances through the central ray (a plane's
// distance does not turn a beam), but a beam clipped by facet edges changes its
// cross-section, and so its centroid and its flux, as the facets move; on a brilliant's
// slivers by pixels and tens of per cent per 10 um. These slopes let the fit determine
// the distances from the centroids and fluxes (inverse/trace_cost.h).

#include <vector>

#include "forward/stone.h"
#include "inverse/fit_parameters.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// Fills each beam's distance_slopes for the photo at the parameters (beams: that photo's
// prediction at exactly those parameters). A beam whose path (facets and events) does not
// occur exactly once in the prediction with a facet moved by step_mm gets no slope for
// that facet: a beam that vanishes or splits within the step has no derivative there.
// Costs one prediction per facet.
void add_distance_slopes(const forward::Stone& cad, const FitParameters& parameters,
                         const PhotoObservation& photo, int photo_index,
                         const PredictionOptions& options, double step_mm,
                         std::vector<PredictedBeam>* beams);

}  // namespace facetlab::inverse
