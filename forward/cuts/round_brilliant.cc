#include "forward/cuts/round_brilliant.h"

#include "forward/cuts/facet_labels.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr double kCosSector = 0.92387953251128675613;  // cos 22.5 deg

// A relation between parameters broken: one line naming the parameter and its value.
[[noreturn]] void refuse(const std::string& name, double value, const std::string& problem) {
  throw InputError(located("cut round_brilliant",
                           "parameter '" + name + "' = " + format_parameter_value(value), problem));
}

// The smallest star length (fraction) whose tips lie below the table corners:
// r_S cos 22.5 > r_T with r_S = r_T cos 22.5 + s (R - r_T cos 22.5), solved for s.
double minimum_star_fraction(double table_fraction) {
  const double c = kCosSector;
  return table_fraction * (1.0 - c * c) / (c * (1.0 - table_fraction * c));
}

// How far the upper plus lower girdle facets dip below the girdle height at the corners a
// 32-facet girdle adds (azimuth 11.25 deg between G_0 and H_0), as a fraction of D. Each
// facet falls linearly across the chord G H; the added corner lies R (1 - cos 11.25) beyond
// the chord; the facet's slope is (height of S or L above the girdle) / (horizontal distance
// of S or L from the chord, measured along 11.25 deg).
double girdle_dip_fraction(const RoundBrilliantParameters<double>& p) {
  const double cos_eighth = std::cos(kPi / 16.0);  // cos 11.25 deg
  const double r_table = p.table_fraction;         // in units of R
  const double r_star =
      r_table * kCosSector + p.star_length_fraction * (1.0 - r_table * kCosSector);
  const double r_lower = 1.0 - p.lower_girdle_fraction;
  // The slope of the facets through a tip at radius r_tip on a tier of tilt angle_rad.
  const auto slope = [&](double r_tip, double angle_rad) {
    return (1.0 - r_tip * kCosSector) * std::tan(angle_rad) / ((1.0 - r_tip) * cos_eighth);
  };
  const double upper_slope = slope(r_star, p.crown_angle_rad);
  const double lower_slope = slope(r_lower, p.pavilion_angle_rad);
  // In units of R; D = 2 R.
  return 0.5 * (upper_slope + lower_slope) * (1.0 - cos_eighth);
}

}  // namespace

CutInfo round_brilliant_cut_info() {
  CutInfo info;
  info.type = "round_brilliant";
  info.description =
      "round brilliant: table, 8 bezels, 8 stars, 16 upper girdle, 8 pavilion mains, 16 lower "
      "girdle facets (57); optional culet and 16 or 32 girdle facets";
  info.parameters = {
      {"girdle_diameter_mm", 5.0, "mm",
       "D: corner-to-corner width of the 16-gon girdle (the circle through its corners)",
       high_closed_range(0.0, 1000.0)},
      tilt_parameter("crown_angle_deg", 34.5, "angle between each bezel and the girdle plane"),
      tilt_parameter("pavilion_angle_deg", 40.75,
                     "angle between each pavilion main and the girdle plane"),
      {"table_pct", 57.0, "%",
       "corner-to-corner width of the octagonal table (corners on the bezel axes), per cent of D",
       open_range(0.0, 100.0)},
      {"star_length_pct", 50.0, "%",
       "horizontal length of a star from the table edge to its tip, per cent of the distance "
       "from the table edge to the girdle along the star's axis",
       open_range(0.0, 100.0)},
      {"lower_girdle_pct", 77.0, "%",
       "lower half length: horizontal distance from the girdle to the lower girdle tip, per cent "
       "of the distance from the girdle to the centre",
       open_range(0.0, 100.0)},
      {"girdle_thickness_pct", 0.0, "%",
       "height of the vertical girdle at the 16 main and half points, per cent of D; 0: sharp "
       "girdle without girdle facets",
       closed_range(0.0, 100.0)},
      {"girdle_facets", 16.0, "count",
       "number of vertical girdle facets, 16 or 32 (when girdle "
       "thickness > 0)",
       count_range(16.0, 32.0)},
      {"culet_pct", 0.0, "%",
       "corner-to-corner width of the octagonal culet facet, per cent of D; 0: pointed culet",
       low_closed_range(0.0, 100.0)},
  };
  return info;
}

void check_round_brilliant_parameters(const CutValues<double>& values) {
  using V = RoundBrilliantValue;
  const double table_pct = values.values[V::kTablePct];
  const double star_pct = values.values[V::kStarLengthPct];
  const double minimum_star_pct = 100.0 * minimum_star_fraction(table_pct / 100.0);
  if (!(star_pct > minimum_star_pct)) {
    refuse("star_length_pct", star_pct,
           minimum_star_pct < 100.0
               ? "must exceed " + format_parameter_value(minimum_star_pct) +
                     " for table_pct = " + format_parameter_value(table_pct) +
                     " (the star tips must lie below the table corners)"
               : "no star length fits table_pct = " + format_parameter_value(table_pct) +
                     " (the table must be narrower than " +
                     format_parameter_value(100.0 * kCosSector) +
                     " % for star tips below its corners)");
  }
  const double lower_pct = values.values[V::kLowerGirdlePct];
  const double culet_pct = values.values[V::kCuletPct];
  if (!(culet_pct < 100.0 - lower_pct)) {
    refuse("culet_pct", culet_pct,
           "must be below 100 - lower_girdle_pct = " + format_parameter_value(100.0 - lower_pct) +
               " (the culet must stay above the lower girdle tips)");
  }
  const double girdle_facets = values.values[V::kGirdleFacets];
  if (girdle_facets != 16.0 && girdle_facets != 32.0) {
    refuse("girdle_facets", girdle_facets, "must be 16 or 32");
  }
  const RoundBrilliantParameters<double> p = round_brilliant_parameters(values);
  const double girdle_pct = values.values[V::kGirdleThicknessPct];
  const double dip_pct = 100.0 * girdle_dip_fraction(p);
  if (p.girdle_facets == 32 && !(girdle_pct > dip_pct)) {
    refuse("girdle_thickness_pct", girdle_pct,
           "must exceed " + format_parameter_value(dip_pct) +
               " with 32 girdle facets (the upper and lower girdle facets dip that far between "
               "the 16 main and half points)");
  }
}

std::vector<Facet> round_brilliant_facets(const RoundBrilliantParameters<double>& parameters) {
  std::vector<FacetLabel> labels = {{"table", "table"}};
  append_numbered_labels(labels, "bezel", "crown", 8);
  append_numbered_labels(labels, "star", "crown", 8);
  append_numbered_labels(labels, "upper_girdle", "crown", 16);
  if (parameters.girdle_facets > 0) {
    append_numbered_labels(labels, "girdle", "girdle", parameters.girdle_facets);
  }
  append_numbered_labels(labels, "pavilion", "pavilion", 8);
  append_numbered_labels(labels, "lower_girdle", "pavilion", 16);
  if (parameters.with_culet) labels.push_back({"culet", "culet"});
  return labelled_facets(round_brilliant_planes(parameters), labels);
}

}  // namespace facetlab::forward
