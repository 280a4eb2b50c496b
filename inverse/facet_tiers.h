#pragma once

// Facets tied by symmetry: a tier is the facets of one group (table, crown, pavilion, ...)
// with the same CAD slope (angle of the normal to the stone's z axis, to 0.01 deg), such as
// a chaton's eight crown facets or a brilliant's eight bezels. The tier model
// (inverse/cut_model.h, --model tiers, and the optional coarse first passes) fits one slope
// and one distance change per tier.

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

}  // namespace facetlab::inverse
