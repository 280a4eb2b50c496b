#pragma once

// How far a fitted stone is from a reference (the truth of a rendered photo, or a stone
// measured another way), facet by facet, in the rig frame: the frame a photo measures
// (inverse/gauge.h). Facets are paired by name.

#include <string>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"

namespace facetlab::inverse {

struct FacetDifference {
  std::string name;
  double normal_deg = 0.0;   // angle between the two rig-frame normals
  double distance_mm = 0.0;  // rig-frame distance, fitted - reference
};

struct StoneDifference {
  std::vector<FacetDifference> facets;
  double worst_normal_deg = 0.0;
  double rms_normal_deg = 0.0;
  double worst_distance_mm = 0.0;     // largest |difference|
  std::vector<std::string> unpaired;  // facet names found in only one of the stones
};

StoneDifference compare_in_rig(const forward::Stone& fitted, const forward::StonePose& fitted_pose,
                               const forward::Stone& reference,
                               const forward::StonePose& reference_pose);

}  // namespace facetlab::inverse
