#pragma once

// Rounded edges approximated by narrow facets (thesis Fig. 8.9): the third way to model
// protrusions, with nothing but the ordinary beam tracer. Each rounded edge between facets
// a and b becomes k planes tangent to its rounded surface, at the turns
// alpha_i = (i - 1/2) turn / k of the normal from a's toward b's (i = 1..k).

#include <string>

#include "forward/scene.h"
#include "forward/stone.h"
#include "forward/trace_result.h"
#include "forward/tracer.h"

namespace facetlab::forward {

// The name of narrow facet i (1..k, from a toward b) of the edge between facets a and b.
std::string narrow_facet_name(const std::string& facet_a, const std::string& facet_b, int i);

// Which edge a narrow facet belongs to, from its index in a narrow-facet stone.
struct NarrowFacetOrigin {
  int facet_a = -1;  // original facet indices, the pair's order
  int facet_b = -1;
  int i = 0;  // 1..k, from facet_a toward facet_b
};

struct NarrowFacetStone {
  Stone stone;  // the original facets first (same indices), then the narrow ones
  int original_facets = 0;
  int k = 0;
  std::vector<NarrowFacetOrigin> origin;  // per narrow facet (index - original_facets)
};

// Every edge with a positive rounding (constant radius or curvature profile, as
// stone.edges gives it) replaced by k narrow facets; sharp edges stay. The rounded
// surface's cross-section has radius of curvature R(alpha) and is tangent to both facets.
NarrowFacetStone narrow_facet_stone(const Stone& stone, int k);

// Traces the scene through the narrow-facet stone and gives every beam whose path uses
// original facets only the protrusions its narrow-facet neighbours draw: for the edge cut
// at step j, the beams whose path differs only at j, through that edge's narrow facets.
TraceResult trace_with_narrow_facets(const Stone& stone, const Scene& scene, int k,
                                     const TraceOptions& options);

}  // namespace facetlab::forward
