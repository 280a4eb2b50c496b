#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "forward/scene.h"
#include "forward/trace_result.h"

namespace facetlab::forward {

inline constexpr const char* kTracesFormat = "facetlab.traces/1";
inline constexpr const char* kBeamTreeFormat = "facetlab.beamtree/1";

// The output of `facetlab trace` (docs/formats.md "Traces"): exit
// beams with facet names in their paths, the energy balance, what was modelled, and the
// scene traced. Facet indices are named from result.facet_names; an index outside it is a
// tracer bug and throws std::out_of_range.
nlohmann::json traces_to_json(const TraceResult& result, const Scene& scene);

// The beam tree (thesis ch. 6.2) as facetlab.beamtree/1: one entry per node, in node order.
nlohmann::json tree_to_json(const BeamTree& tree, const std::vector<std::string>& facet_names);

}  // namespace facetlab::forward
