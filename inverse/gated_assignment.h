#pragma once

// Step 5 of the matcher (inverse/correspondence.h): the optimal partial assignment of
// predicted to detected traces over the pairs within the gate, each pair costing less than
// leaving both unmatched (1). Every trace has a dummy partner at cost 1/2; the pairs split
// into independent connected components, each solved exactly by dlib's Hungarian solver.

#include <vector>

#include "inverse/correspondence.h"

namespace facetlab::inverse {

// A candidate pair of predicted and detected trace.
struct TraceEdge {
  int predicted;
  int detected;
  double cost;  // < 1 (gate cost units)
};

// The assignment minimising the sum of matched costs plus 1/2 per unmatched trace on either
// side, over n_predicted and n_detected traces; each match carries its edge's cost (the
// distance is left for the caller). Costs resolve 2^-20 of the gate cost or better.
std::vector<TraceMatch> assign_gated_pairs(const std::vector<TraceEdge>& edges, int n_predicted,
                                           int n_detected);

}  // namespace facetlab::inverse
