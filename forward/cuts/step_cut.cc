#include "forward/cuts/step_cut.h"

#include "forward/cuts/facet_labels.h"

namespace facetlab::forward {

CutInfo chaton_cut_info() {
  CutInfo info;
  info.type = "chaton";
  info.description =
      "octagonal chaton: table, 8 crown and 8 pavilion facets at azimuths k*45 deg meeting in "
      "a point; optional 8 girdle facets and a culet";
  info.parameters = {
      {"girdle_diameter_mm", 5.0, "mm",
       "D: corner-to-corner width of the octagonal girdle (its circumscribed circle)",
       high_closed_range(0.0, 1000.0)},
      tilt_parameter("crown_angle_deg", 40.0,
                     "angle between each crown facet and the girdle plane"),
      tilt_parameter("pavilion_angle_deg", 43.0,
                     "angle between each pavilion facet and the girdle plane"),
      {"table_pct", 50.0, "%", "corner-to-corner width of the octagonal table, per cent of D",
       open_range(0.0, 100.0)},
      {"girdle_thickness_pct", 0.0, "%",
       "height of the vertical girdle, per cent of D; 0: no girdle facets (sharp girdle)",
       closed_range(0.0, 100.0)},
      {"culet_pct", 0.0, "%",
       "corner-to-corner width of the octagonal culet facet, per cent of D; 0: pointed culet",
       low_closed_range(0.0, 100.0)},
  };
  return info;
}

CutInfo square_cut_info() {
  CutInfo info;
  info.type = "square";
  info.description =
      "square cut (thesis ch. 9.4.2): square table, 4 crown and 4 pavilion facets meeting in a "
      "point; optional 4 girdle facets and a culet";
  info.parameters = {
      {"side_mm", 5.0, "mm", "s: side of the square girdle outline",
       high_closed_range(0.0, 1000.0)},
      tilt_parameter("crown_angle_deg", 42.0,
                     "angle between each crown facet and the girdle plane"),
      tilt_parameter("pavilion_angle_deg", 42.0,
                     "angle between each pavilion facet and the girdle plane"),
      {"table_pct", 46.0, "%", "side of the square table, per cent of s", open_range(0.0, 100.0)},
      {"girdle_thickness_pct", 0.0, "%",
       "height of the vertical girdle, per cent of s; 0: no girdle facets",
       closed_range(0.0, 100.0)},
      {"culet_pct", 0.0, "%", "side of the square culet facet, per cent of s; 0: pointed",
       low_closed_range(0.0, 100.0)},
  };
  return info;
}

std::vector<Facet> step_cut_facets(const StepCutParameters<double>& parameters) {
  const int sides = parameters.outline.sides;
  std::vector<FacetLabel> labels = {{"table", "table"}};
  append_numbered_labels(labels, "crown", "crown", sides);
  if (parameters.with_girdle) append_numbered_labels(labels, "girdle", "girdle", sides);
  append_numbered_labels(labels, "pavilion", "pavilion", sides);
  if (parameters.with_culet) labels.push_back({"culet", "culet"});
  return labelled_facets(step_cut_planes(parameters), labels);
}

}  // namespace facetlab::forward
