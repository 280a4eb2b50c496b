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

FlatSquareParameters<double> flat_square_parameters(
    const std::map<std::string, double>& parameters) {
  FlatSquareParameters<double> p;
  p.side_mm = parameter_value(parameters, "side_mm");
  p.thickness_mm = parameter_value(parameters, "thickness_mm");
  return p;
}

FlatCircleParameters<double> flat_circle_parameters(
    const std::map<std::string, double>& parameters) {
  FlatCircleParameters<double> p;
  p.diameter_mm = parameter_value(parameters, "diameter_mm");
  p.thickness_mm = parameter_value(parameters, "thickness_mm");
  p.sides = static_cast<int>(parameter_value(parameters, "sides"));
  return p;
}

std::vector<Facet> flat_square_facets(const FlatSquareParameters<double>& parameters) {
  std::vector<FacetLabel> labels = {{"table", "table"}, {"base", "base"}};
  append_numbered_labels(labels, "side", "side", 4);
  return labelled_facets(flat_square_planes(parameters), labels);
}

std::vector<Facet> flat_circle_facets(const FlatCircleParameters<double>& parameters) {
  std::vector<FacetLabel> labels = {{"table", "table"}, {"base", "base"}};
  append_numbered_labels(labels, "side", "side", parameters.sides);
  return labelled_facets(flat_circle_planes(parameters), labels);
}

}  // namespace facetlab::forward
