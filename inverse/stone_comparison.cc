#include "inverse/stone_comparison.h"

#include <Eigen/Geometry>
#include <cmath>

#include "util/math.h"

namespace facetlab::inverse {

StoneDifference compare_in_rig(const forward::Stone& fitted, const forward::StonePose& fitted_pose,
                               const forward::Stone& reference,
                               const forward::StonePose& reference_pose) {
  StoneDifference difference;
  double sum_squares = 0.0;
  for (const forward::Facet& facet : fitted.facets) {
    const int r = reference.facet_index(facet.name);
    if (r < 0) {
      difference.unpaired.push_back(facet.name);
      continue;
    }
    const forward::Facet& ref = reference.facets[r];
    const Eigen::Vector3d n_fit = fitted_pose.rig_from_stone_rotation * facet.normal_in_stone;
    const Eigen::Vector3d n_ref = reference_pose.rig_from_stone_rotation * ref.normal_in_stone;
    FacetDifference d;
    d.name = facet.name;
    d.normal_deg = std::atan2(n_fit.cross(n_ref).norm(), n_fit.dot(n_ref)) * 180.0 / kPi;
    d.distance_mm = (facet.distance_mm + n_fit.dot(fitted_pose.rig_from_stone_translation_mm)) -
                    (ref.distance_mm + n_ref.dot(reference_pose.rig_from_stone_translation_mm));
    difference.worst_normal_deg = std::max(difference.worst_normal_deg, d.normal_deg);
    difference.worst_distance_mm = std::max(difference.worst_distance_mm, std::abs(d.distance_mm));
    sum_squares += d.normal_deg * d.normal_deg;
    difference.facets.push_back(d);
  }
  for (const forward::Facet& facet : reference.facets)
    if (fitted.facet_index(facet.name) < 0) difference.unpaired.push_back(facet.name);
  if (!difference.facets.empty())
    difference.rms_normal_deg = std::sqrt(sum_squares / difference.facets.size());
  return difference;
}

}  // namespace facetlab::inverse
