#include "inverse/facet_tiers.h"

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "inverse/fit_results.h"
#include "util/math.h"

namespace facetlab::inverse {

FacetTiers facet_tiers(const forward::Stone& cad) {
  FacetTiers tiers;
  std::map<std::pair<std::string, long>, int> index;
  for (const forward::Facet& facet : cad.facets) {
    const Eigen::Vector3d n = facet.normal_in_stone.normalized();
    const double slope_deg = std::acos(std::min(1.0, std::abs(n.z()))) * 180.0 / kPi;
    const std::pair<std::string, long> key{facet.group + (n.z() < 0 ? "-" : "+"),
                                           std::lround(slope_deg * 100.0)};
    const auto found = index.find(key);
    const int tier = found != index.end() ? found->second : (index[key] = tiers.tiers++);
    tiers.tier_of_facet.push_back(tier);
    tiers.cad_normal.push_back(n);
    tiers.slope_direction.push_back(cad_tangent_basis(n).slope);
    tiers.cad_distance_mm.push_back(facet.distance_mm);
  }
  return tiers;
}

}  // namespace facetlab::inverse
