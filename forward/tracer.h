#pragma once

#include "forward/beam_split.h"
#include "forward/scene.h"
#include "forward/stone.h"
#include "forward/trace_result.h"

namespace facetlab::forward {

struct TraceOptions {
  bool record_tree = false;  // keep every beam segment as a BeamTree node (memory!)
};

// Traces every input beam of the scene, for its wavelength, through the stone placed by
// scene.stone_pose (thesis ch. 6-7): exact splits among facets, Fresnel/Mueller interactions,
// absorption by the closed form of eq. 7.30, until the scene's limits. Exit beams are in the
// rig frame and carried to the scene's screen. Throws InputError for a scene the stone
// cannot be traced in (e.g. a beam of zero area).
TraceResult trace_scene(const Stone& stone, const Scene& scene, const TraceOptions& options = {});

// A stone with its solid computed once (exact CGAL geometry costs milliseconds), for
// tracing many scenes or wavelengths with the same facets.
struct PreparedStone {
  Stone stone;
  StoneFaces faces;
  double radius_mm = 0.0;  // largest distance of a vertex from the stone frame's origin
};
PreparedStone prepare_stone(const Stone& stone);
TraceResult trace_scene(const PreparedStone& stone, const Scene& scene,
                        const TraceOptions& options = {});

}  // namespace facetlab::forward
