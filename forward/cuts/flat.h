#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// The two flat reference shapes of thesis ch. 9.4.2 (Table 9.1): plates lying in the girdle
// plane, centred so that z = 0 is their middle plane; the top facet is "table" (+z), the
// bottom one "base" (-z), the vertical sides "side_1".."side_n".

// flat_square: a square plate of side s and thickness t; side_{k+1} faces azimuth k*90 deg.
template <typename T>
struct FlatSquareParameters {
  T side_mm = T(5.0);
  T thickness_mm = T(1.0);
};

// flat_circle: a disc of diameter D approximated by a regular n-gon prism whose corners lie
// on the circle of diameter D (the n-gon is inscribed in the disc); side_{k+1} faces azimuth
// k * 360/n deg. The number of sides fixes the facet set, hence an int.
template <typename T>
struct FlatCircleParameters {
  T diameter_mm = T(5.0);
  T thickness_mm = T(1.0);
  int sides = 64;
};

// Planes: table, base, side_1..side_4.
template <typename T>
std::vector<Plane<T>> flat_square_planes(const FlatSquareParameters<T>& p) {
  const T half_thickness_mm = p.thickness_mm * 0.5;
  std::vector<Plane<T>> planes = {cut_detail::horizontal_plane(half_thickness_mm, true),
                                  cut_detail::horizontal_plane(T(-half_thickness_mm), false)};
  for (int k = 0; k < 4; ++k) {
    planes.push_back(cut_detail::vertical_plane(k * cut_detail::kPi / 2.0, T(p.side_mm * 0.5)));
  }
  return planes;
}

// Planes: table, base, side_1..side_n.
template <typename T>
std::vector<Plane<T>> flat_circle_planes(const FlatCircleParameters<T>& p) {
  const T half_thickness_mm = p.thickness_mm * 0.5;
  const T apothem_mm = p.diameter_mm * 0.5 * std::cos(cut_detail::kPi / p.sides);
  std::vector<Plane<T>> planes = {cut_detail::horizontal_plane(half_thickness_mm, true),
                                  cut_detail::horizontal_plane(T(-half_thickness_mm), false)};
  for (int k = 0; k < p.sides; ++k) {
    planes.push_back(cut_detail::vertical_plane(2.0 * cut_detail::kPi * k / p.sides, apothem_mm));
  }
  return planes;
}

CutInfo flat_square_cut_info();
CutInfo flat_circle_cut_info();
FlatSquareParameters<double> flat_square_parameters(
    const std::map<std::string, double>& parameters);
FlatCircleParameters<double> flat_circle_parameters(
    const std::map<std::string, double>& parameters);
std::vector<Facet> flat_square_facets(const FlatSquareParameters<double>& parameters);
std::vector<Facet> flat_circle_facets(const FlatCircleParameters<double>& parameters);

}  // namespace facetlab::forward
