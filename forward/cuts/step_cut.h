#pragma once

#include <cmath>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/cut_values.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// A step cut with n-fold symmetry: a table, n crown facets and n pavilion facets meeting in
// a point (the culet) over a regular n-gon girdle outline; optional n vertical girdle facets
// and a culet facet. Its two configurations are the chaton and the square cut (below).
//
// Geometry (stone frame: girdle plane z = 0, table up +z), size S, outline apothem a:
// - crown_{k+1}, pavilion_{k+1} and girdle_{k+1} face azimuth k * 360/n deg.
// - The table and culet are n-gons of the girdle's orientation whose widths, measured the
//   way S is (corner to corner or flat to flat), are table * S and culet * S.
// - crown and pavilion angles are measured between facet and girdle plane.
// - girdle_thickness * S = g > 0 adds n vertical girdle facets between z = -g/2 and +g/2;
//   the crown then starts at +g/2 and the pavilion at -g/2.
// - culet > 0 cuts the pavilion point with a horizontal culet facet.
// Heights: table at g/2 + a (1 - table) tan(crown), culet point at -(g/2 + a tan(pavilion)).
//
// The chaton: an octagonal stone, as in Swarovski's chatons. n = 8, S = the girdle
// diameter D, corner to corner (the octagon's circumscribed circle, so the stone passes a
// round hole of diameter D; a = D/2 cos 22.5 deg). Defaults (a documented choice, typical of
// foiled glass chatons): D = 5 mm, crown 40 deg, pavilion 43 deg (above the 41.8 deg critical
// angle of n = 1.5 glass, so light entering the table upright is totally reflected by the
// pavilion even without foil), table 50 %.
//
// The square cut of thesis ch. 9.4.2: n = 4, S = the side s of the square (flat to flat;
// a = s/2). Defaults of thesis ch. 9.4.2: "upper and lower facet angle 96 deg, the side of
// the table is 0.46 of the stone side". A tilt from the girdle plane cannot exceed 90 deg,
// so we read 96 deg as the apex angle of the cross-section through two opposite facets (the
// angle at which opposite lower facets meet at the culet, and opposite upper facets above
// the table): 180 - 2 * 42 = 96, so crown = pavilion = 42 deg; table_pct = 46.
template <typename T>
struct StepCutParameters {
  RegularOutline outline;
  T size_mm = T(0.0);
  T crown_angle_rad = T(0.0);
  T pavilion_angle_rad = T(0.0);
  T table_fraction = T(0.0);             // of the size
  T girdle_thickness_fraction = T(0.0);  // of the size; used only with with_girdle
  T culet_fraction = T(0.0);             // of the size; used only with with_culet
  // Which facets exist. Fixed by the caller (not by T values), so a fit keeps the facet set.
  bool with_girdle = false;
  bool with_culet = false;
};

inline constexpr RegularOutline kChatonOutline = {8, true};
inline constexpr RegularOutline kSquareOutline = {4, false};

// The step cut's parameters in catalogue order (chaton_cut_info, square_cut_info).
struct StepCutValue {
  enum : int {
    kSizeMm,  // girdle_diameter_mm (chaton), side_mm (square)
    kCrownAngleDeg,
    kPavilionAngleDeg,
    kTablePct,
    kGirdleThicknessPct,
    kCuletPct,
    kCount
  };
};

template <typename T>
StepCutParameters<T> step_cut_parameters(const RegularOutline& outline, const CutValues<T>& v) {
  using V = StepCutValue;
  StepCutParameters<T> p;
  p.outline = outline;
  p.size_mm = v.values[V::kSizeMm];
  p.crown_angle_rad = radians_from_degrees(v.values[V::kCrownAngleDeg]);
  p.pavilion_angle_rad = radians_from_degrees(v.values[V::kPavilionAngleDeg]);
  p.table_fraction = fraction_from_percent(v.values[V::kTablePct]);
  p.girdle_thickness_fraction = fraction_from_percent(v.values[V::kGirdleThicknessPct]);
  p.culet_fraction = fraction_from_percent(v.values[V::kCuletPct]);
  p.with_girdle = fraction_from_percent(v.layout[V::kGirdleThicknessPct]) > 0.0;
  p.with_culet = fraction_from_percent(v.layout[V::kCuletPct]) > 0.0;
  return p;
}

// Planes in this order: table, crown_1..n, girdle_1..n (with_girdle), pavilion_1..n,
// culet (with_culet).
template <typename T>
std::vector<Plane<T>> step_cut_planes(const StepCutParameters<T>& p) {
  using std::tan;
  const int sides = p.outline.sides;
  const T apothem_mm = p.outline.apothem_mm(p.size_mm);
  const T half_girdle_mm = p.with_girdle ? p.girdle_thickness_fraction * p.size_mm * 0.5 : T(0.0);
  std::vector<Plane<T>> planes;
  const T table_z_mm =
      half_girdle_mm + apothem_mm * (T(1.0) - p.table_fraction) * tan(p.crown_angle_rad);
  planes.push_back(cut_detail::horizontal_plane(table_z_mm, true));
  for (int k = 0; k < sides; ++k) {
    planes.push_back(cut_detail::tilted_plane(p.outline.side_azimuth_rad(k), p.crown_angle_rad,
                                              true, apothem_mm, half_girdle_mm));
  }
  if (p.with_girdle) {
    for (int k = 0; k < sides; ++k)
      planes.push_back(cut_detail::vertical_plane(p.outline.side_azimuth_rad(k), apothem_mm));
  }
  for (int k = 0; k < sides; ++k) {
    planes.push_back(cut_detail::tilted_plane(p.outline.side_azimuth_rad(k), p.pavilion_angle_rad,
                                              false, apothem_mm, T(-half_girdle_mm)));
  }
  if (p.with_culet) {
    const T culet_z_mm =
        -(half_girdle_mm + apothem_mm * (T(1.0) - p.culet_fraction) * tan(p.pavilion_angle_rad));
    planes.push_back(cut_detail::horizontal_plane(culet_z_mm, false));
  }
  return planes;
}

CutInfo chaton_cut_info();
CutInfo square_cut_info();

// Named, grouped facets: "table", "crown_1".."crown_n", "girdle_1".."girdle_n",
// "pavilion_1".."pavilion_n", "culet".
std::vector<Facet> step_cut_facets(const StepCutParameters<double>& parameters);

}  // namespace facetlab::forward
