#pragma once

// Facets tied by symmetry: a tier is the facets of one group (table, crown, pavilion, ...)
// with the same CAD slope (angle of the normal to the stone's z axis, to 0.01 deg), such as
// a chaton's eight crown facets or a brilliant's eight bezels. A first round fits one slope
// change per tier (inverse/trace_cost.h's TierTiltCost): few parameters, which wrong first
// matches cannot bend the way they bend 57 free facets.

#include <Eigen/Core>
#include <vector>

#include "forward/stone.h"

namespace facetlab::inverse {

struct FacetTiers {
  std::vector<int> tier_of_facet;
  int tiers = 0;
  std::vector<Eigen::Vector3d> cad_normal;       // per facet, unit
  std::vector<Eigen::Vector3d> slope_direction;  // per facet: steeper (inverse/fit_results.h)
  std::vector<double> cad_distance_mm;
};

FacetTiers facet_tiers(const forward::Stone& cad);

// The per-facet normals of tier slope changes (rad).
std::vector<Eigen::Vector3d> tier_normals(const FacetTiers& tiers,
                                          const std::vector<double>& tier_angle_rad);

}  // namespace facetlab::inverse
