#pragma once

#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/cut_values.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// The two flat reference shapes of thesis ch. 9.4.2 (Table 9.1): plates lying in the girdle
// plane, centred so that z = 0 is their middle plane; the top facet is "table" (+z), the
// bottom one "base" (-z), the vertical sides "side_1".."side_n", side_{k+1} facing azimuth
// k * 360/n deg.
// - flat_square: a square plate of side s (flat to flat) and thickness t.
// - flat_circle: a disc of diameter D approximated by a regular n-gon prism whose corners lie
//   on the circle of diameter D (the n-gon is inscribed in the disc, sized corner to corner).
template <typename T>
struct FlatPlateParameters {
  RegularOutline outline;
  T size_mm = T(0.0);  // side s (flat_square) or diameter D (flat_circle)
  T thickness_mm = T(0.0);
};

// The plates' parameters in catalogue order (flat_square_cut_info, flat_circle_cut_info).
struct FlatPlateValue {
  enum : int {
    kSizeMm,  // side_mm (flat_square), diameter_mm (flat_circle)
    kThicknessMm,
    kSides,  // flat_circle only: the number of sides fixes the facet set, hence a layout value
    kCount
  };
};

template <typename T>
FlatPlateParameters<T> flat_square_parameters(const CutValues<T>& v) {
  return {RegularOutline{4, false}, v.values[FlatPlateValue::kSizeMm],
          v.values[FlatPlateValue::kThicknessMm]};
}

template <typename T>
FlatPlateParameters<T> flat_circle_parameters(const CutValues<T>& v) {
  const int sides = static_cast<int>(v.layout[FlatPlateValue::kSides]);
  return {RegularOutline{sides, true}, v.values[FlatPlateValue::kSizeMm],
          v.values[FlatPlateValue::kThicknessMm]};
}

// Planes: table, base, side_1..side_n.
template <typename T>
std::vector<Plane<T>> flat_plate_planes(const FlatPlateParameters<T>& p) {
  const T half_thickness_mm = p.thickness_mm * 0.5;
  const T apothem_mm = p.outline.apothem_mm(p.size_mm);
  std::vector<Plane<T>> planes = {cut_detail::horizontal_plane(half_thickness_mm, true),
                                  cut_detail::horizontal_plane(T(-half_thickness_mm), false)};
  for (int k = 0; k < p.outline.sides; ++k) {
    planes.push_back(cut_detail::vertical_plane(p.outline.side_azimuth_rad(k), apothem_mm));
  }
  return planes;
}

CutInfo flat_square_cut_info();
CutInfo flat_circle_cut_info();
std::vector<Facet> flat_plate_facets(const FlatPlateParameters<double>& parameters);

}  // namespace facetlab::forward
