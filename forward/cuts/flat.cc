#include "forward/cuts/flat.h"

#include "forward/cuts/facet_labels.h"

namespace facetlab::forward {

CutInfo flat_square_cut_info() {
  CutInfo info;
  info.type = "flat_square";
  info.description = "square plate (thesis ch. 9.4.2): table, base and 4 sides";
  info.parameters = {
      {"side_mm", 5.0, "mm", "side of the square", high_closed_range(0.0, 1000.0)},
      {"thickness_mm", 1.0, "mm", "distance between table and base",
       high_closed_range(0.0, 1000.0)},
  };
  return info;
}

CutInfo flat_circle_cut_info() {
  CutInfo info;
  info.type = "flat_circle";
  info.description =
      "disc (thesis ch. 9.4.2) approximated by a regular n-gon prism inscribed in the circle: "
      "table, base and n sides";
  info.parameters = {
      {"diameter_mm", 5.0, "mm", "diameter of the circle through the n-gon's corners",
       high_closed_range(0.0, 1000.0)},
      {"thickness_mm", 1.0, "mm", "distance between table and base",
       high_closed_range(0.0, 1000.0)},
      {"sides", 64.0, "count", "number of vertical side facets", count_range(3.0, 1024.0)},
  };
  return info;
}

std::vector<Facet> flat_plate_facets(const FlatPlateParameters<double>& parameters) {
  std::vector<FacetLabel> labels = {{"table", "table"}, {"base", "base"}};
  append_numbered_labels(labels, "side", "side", parameters.outline.sides);
  return labelled_facets(flat_plate_planes(parameters), labels);
}

}  // namespace facetlab::forward
