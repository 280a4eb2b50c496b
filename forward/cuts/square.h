#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// The square cut of thesis ch. 9.4.2: a square table, 4 crown ("upper") facets and 4 pavilion
// ("lower") facets meeting in a point; optional 4 vertical girdle facets and a culet.
//
// Geometry (girdle plane z = 0, table up +z): the girdle outline is a square of side s whose
// sides face azimuths k * 90 deg (crown_{k+1}, pavilion_{k+1}, girdle_{k+1} face k * 90 deg).
// table_pct, culet_pct and girdle_thickness_pct are per cent of s (table and culet are
// squares of side table * s and culet * s). Angles are between facet and girdle plane.
// Table at g/2 + s/2 (1 - table) tan(crown); pavilion point at -(g/2 + s/2 tan(pavilion)).
//
// Defaults from the seed: "upper and lower facet angle 96 deg, the side of the table is
// 0.46 of the stone side". A tilt from the girdle plane cannot exceed 90 deg, so we read
// 96 deg as the apex angle of the cross-section through two opposite facets (the angle at
// which opposite lower facets meet at the culet, and opposite upper facets above the
// table): 180 - 2 * 42 = 96, so crown = pavilion = 42 deg; table_pct = 46.
template <typename T>
struct SquareParameters {
  T side_mm = T(5.0);
  T crown_angle_rad = T(42.0 * cut_detail::kPi / 180.0);
  T pavilion_angle_rad = T(42.0 * cut_detail::kPi / 180.0);
  T table_fraction = T(0.46);            // table side / s
  T girdle_thickness_fraction = T(0.0);  // girdle height / s; used only with with_girdle
  T culet_fraction = T(0.0);             // culet side / s; used only with with_culet
  bool with_girdle = false;
  bool with_culet = false;
};

// Planes in this order: table, crown_1..4, girdle_1..4 (with_girdle), pavilion_1..4,
// culet (with_culet).
template <typename T>
std::vector<Plane<T>> square_planes(const SquareParameters<T>& p) {
  using cut_detail::kPi;
  using std::tan;
  const T apothem_mm = p.side_mm * 0.5;
  const T half_girdle_mm = p.with_girdle ? p.girdle_thickness_fraction * p.side_mm * 0.5 : T(0.0);
  std::vector<Plane<T>> planes;
  planes.push_back(cut_detail::horizontal_plane(
      T(half_girdle_mm + apothem_mm * (T(1.0) - p.table_fraction) * tan(p.crown_angle_rad)), true));
  for (int k = 0; k < 4; ++k) {
    const double azimuth_rad = k * kPi / 2.0;
    planes.push_back(
        cut_detail::tilted_plane(azimuth_rad, p.crown_angle_rad, true, apothem_mm, half_girdle_mm));
  }
  if (p.with_girdle) {
    for (int k = 0; k < 4; ++k)
      planes.push_back(cut_detail::vertical_plane(k * kPi / 2.0, apothem_mm));
  }
  for (int k = 0; k < 4; ++k) {
    const double azimuth_rad = k * kPi / 2.0;
    planes.push_back(cut_detail::tilted_plane(azimuth_rad, p.pavilion_angle_rad, false, apothem_mm,
                                              T(-half_girdle_mm)));
  }
  if (p.with_culet) {
    planes.push_back(cut_detail::horizontal_plane(
        T(-(half_girdle_mm + apothem_mm * (T(1.0) - p.culet_fraction) * tan(p.pavilion_angle_rad))),
        false));
  }
  return planes;
}

CutInfo square_cut_info();
SquareParameters<double> square_parameters(const std::map<std::string, double>& parameters);

// "table", "crown_1".."crown_4", "girdle_1".."girdle_4", "pavilion_1".."pavilion_4", "culet".
std::vector<Facet> square_facets(const SquareParameters<double>& parameters);

}  // namespace facetlab::forward
