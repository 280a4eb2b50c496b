#pragma once

#include <cmath>
#include <vector>

#include "forward/cuts/cut_info.h"
#include "forward/cuts/cut_values.h"
#include "forward/cuts/plane.h"
#include "forward/stone.h"

namespace facetlab::forward {

// The right-angle prism of thesis ch. 7.4: the cross-section is a right isosceles triangle
// with legs of length leg_mm, extruded along y by length_mm. Posed as a retro-reflector
// for a laser travelling along -z: the hypotenuse faces +z, the two legs face down at 45 deg
// (a beam entering the hypotenuse upright meets leg_a and leg_b at 45 deg), the right-angle
// edge runs along y at the bottom.
//
// Frame: the bounding box is centred at the origin. With h = leg / sqrt(2) (half the
// hypotenuse, also the depth of the right-angle edge below it): the hypotenuse is the plane
// z = h/2, the right-angle edge is the line x = 0, z = -h/2, x runs over [-h, h] and y over
// [-length/2, length/2].
// Facets: hypotenuse (+z), leg_a (normal (-1, 0, -1)/sqrt 2), leg_b ((1, 0, -1)/sqrt 2),
// end_a (-y), end_b (+y); both legs lie at distance leg/4 from the origin.
template <typename T>
struct PrismParameters {
  T leg_mm = T(10.0);
  T length_mm = T(10.0);
};

// The prism's parameters in catalogue order (prism_cut_info).
struct PrismValue {
  enum : int { kLegMm, kLengthMm, kCount };
};

template <typename T>
PrismParameters<T> prism_parameters(const CutValues<T>& v) {
  return {v.values[PrismValue::kLegMm], v.values[PrismValue::kLengthMm]};
}

// Planes: hypotenuse, leg_a, leg_b, end_a, end_b.
template <typename T>
std::vector<Plane<T>> prism_planes(const PrismParameters<T>& p) {
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
  const T half_depth_mm = p.leg_mm * (0.5 * inv_sqrt2);
  std::vector<Plane<T>> planes(5);
  planes[0] = cut_detail::horizontal_plane(half_depth_mm, true);
  planes[1].normal = Vec3<T>(T(-inv_sqrt2), T(0.0), T(-inv_sqrt2));
  planes[1].distance_mm = p.leg_mm * 0.25;
  planes[2].normal = Vec3<T>(T(inv_sqrt2), T(0.0), T(-inv_sqrt2));
  planes[2].distance_mm = p.leg_mm * 0.25;
  planes[3].normal = Vec3<T>(T(0.0), T(-1.0), T(0.0));
  planes[3].distance_mm = p.length_mm * 0.5;
  planes[4].normal = Vec3<T>(T(0.0), T(1.0), T(0.0));
  planes[4].distance_mm = p.length_mm * 0.5;
  return planes;
}

CutInfo prism_cut_info();
std::vector<Facet> prism_facets(const PrismParameters<double>& parameters);

}  // namespace facetlab::forward
