#include "forward/cuts/prism.h"

#include "forward/cuts/facet_labels.h"

namespace facetlab::forward {

CutInfo prism_cut_info() {
  CutInfo info;
  info.type = "prism";
  info.description =
      "right-angle prism (thesis ch. 7.4): right isosceles triangle cross-section, hypotenuse "
      "up, extruded along y";
  info.parameters = {
      {"leg_mm", 10.0, "mm", "length of each leg of the right-angled triangle",
       high_closed_range(0.0, 1000.0)},
      {"length_mm", 10.0, "mm", "length of the prism along y (between end_a and end_b)",
       high_closed_range(0.0, 1000.0)},
  };
  return info;
}

std::vector<Facet> prism_facets(const PrismParameters<double>& parameters) {
  const std::vector<FacetLabel> labels = {{"hypotenuse", "hypotenuse"},
                                          {"leg_a", "leg"},
                                          {"leg_b", "leg"},
                                          {"end_a", "end"},
                                          {"end_b", "end"}};
  return labelled_facets(prism_planes(parameters), labels);
}

}  // namespace facetlab::forward
