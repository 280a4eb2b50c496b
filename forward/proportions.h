#pragma once

// A faceted stone's proportions as the trade states them (docs/proportions.md): angles of
// the crown and pavilion mains from the girdle plane, and lengths as per cent of the girdle
// diameter D.

#include <array>
#include <string>
#include <vector>

#include "forward/stone.h"
#include "forward/stone_geometry.h"

namespace facetlab::forward {

struct Proportions {
  double girdle_diameter_mm = 0.0;  // D: twice the largest distance of a vertex from the axis
  double crown_angle_deg = 0.0;     // mean tilt of the crown mains
  double pavilion_angle_deg = 0.0;  // mean tilt of the pavilion mains
  double table_pct = 0.0;           // widest extent of the table facet (0 without one)
  double crown_height_pct = 0.0;    // top of the stone to the girdle's upper edge
  double girdle_pct = 0.0;          // the girdle's upper to lower edge at its corners
  double pavilion_depth_pct = 0.0;  // the girdle's lower edge to the bottom of the stone
  double total_depth_pct = 0.0;     // top to bottom
  std::vector<std::string> crown_mains, pavilion_mains;  // facet names the angles average
};

// The proportions in a fixed order, for tables, tolerances and error propagation.
inline constexpr int kProportionCount = 8;
const std::array<const char*, kProportionCount>& proportion_names();  // "crown_angle_deg", ...
std::array<double, kProportionCount> proportion_values(const Proportions& proportions);

// Measures the stone. Throws InputError (naming `source`) when it has no crown or no
// pavilion facet reaching the girdle, so that no angle could be named.
Proportions measure_proportions(const Stone& stone, const StoneGeometry& geometry,
                                const std::string& source);

}  // namespace facetlab::forward
