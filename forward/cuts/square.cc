#include "forward/cuts/square.h"

#include "forward/cuts/facet_labels.h"

namespace facetlab::forward {

CutInfo square_cut_info() {
  CutInfo info;
  info.type = "square";
  info.description =
      "square cut (thesis ch. 9.4.2): square table, 4 crown and 4 pavilion facets meeting in a "
      "point; optional 4 girdle facets and a culet";
  info.parameters = {
      {"side_mm", 5.0, "mm", "s: side of the square girdle outline",
       high_closed_range(0.0, 1000.0)},
      {"crown_angle_deg", 42.0, "deg", "angle between each crown facet and the girdle plane",
       open_range(0.0, 90.0)},
      {"pavilion_angle_deg", 42.0, "deg", "angle between each pavilion facet and the girdle plane",
       open_range(0.0, 90.0)},
      {"table_pct", 46.0, "%", "side of the square table, per cent of s", open_range(0.0, 100.0)},
      {"girdle_thickness_pct", 0.0, "%",
       "height of the vertical girdle, per cent of s; 0: no girdle facets",
       closed_range(0.0, 100.0)},
      {"culet_pct", 0.0, "%", "side of the square culet facet, per cent of s; 0: pointed",
       low_closed_range(0.0, 100.0)},
  };
  return info;
}

SquareParameters<double> square_parameters(const std::map<std::string, double>& parameters) {
  constexpr double kRadPerDeg = cut_detail::kPi / 180.0;
  SquareParameters<double> p;
  p.side_mm = parameter_value(parameters, "side_mm");
  p.crown_angle_rad = parameter_value(parameters, "crown_angle_deg") * kRadPerDeg;
  p.pavilion_angle_rad = parameter_value(parameters, "pavilion_angle_deg") * kRadPerDeg;
  p.table_fraction = parameter_value(parameters, "table_pct") / 100.0;
  p.girdle_thickness_fraction = parameter_value(parameters, "girdle_thickness_pct") / 100.0;
  p.culet_fraction = parameter_value(parameters, "culet_pct") / 100.0;
  p.with_girdle = p.girdle_thickness_fraction > 0.0;
  p.with_culet = p.culet_fraction > 0.0;
  return p;
}

std::vector<Facet> square_facets(const SquareParameters<double>& parameters) {
  std::vector<FacetLabel> labels = {{"table", "table"}};
  append_numbered_labels(labels, "crown", "crown", 4);
  if (parameters.with_girdle) append_numbered_labels(labels, "girdle", "girdle", 4);
  append_numbered_labels(labels, "pavilion", "pavilion", 4);
  if (parameters.with_culet) labels.push_back({"culet", "culet"});
  return labelled_facets(square_planes(parameters), labels);
}

}  // namespace facetlab::forward
