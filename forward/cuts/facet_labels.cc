#include "forward/cuts/facet_labels.h"

#include <stdexcept>

namespace facetlab::forward {

void append_numbered_labels(std::vector<FacetLabel>& labels, const std::string& stem,
                            const std::string& group, int count) {
  for (int k = 1; k <= count; ++k) labels.push_back({stem + "_" + std::to_string(k), group});
}

std::vector<Facet> labelled_facets(const std::vector<Plane<double>>& planes,
                                   const std::vector<FacetLabel>& labels) {
  if (planes.size() != labels.size()) {
    // A programming error in a cut (planes and labels out of step), not bad input.
    throw std::logic_error("cut: " + std::to_string(planes.size()) + " planes but " +
                           std::to_string(labels.size()) + " facet labels");
  }
  std::vector<Facet> facets;
  facets.reserve(planes.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    Facet facet;
    facet.name = labels[i].name;
    facet.group = labels[i].group;
    facet.normal_in_stone = planes[i].normal;
    facet.distance_mm = planes[i].distance_mm;
    facets.push_back(facet);
  }
  return facets;
}

}  // namespace facetlab::forward
