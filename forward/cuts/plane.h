#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "util/math.h"
#include "util/vec.h"

namespace facetlab::forward {

// A facet plane of a parametric cut: the solid is normal . x <= distance_mm (stone frame).
// Templated on the scalar so the same construction runs with double for the forward model
// and with ceres::Jet in a fit. Only Jet-safe operations are used: +, -, *, /, sin, cos,
// tan and sqrt of strictly positive values, and no branch on a T value.
template <typename T>
struct Plane {
  Eigen::Matrix<T, 3, 1> normal;  // outward, unit length
  T distance_mm;
};

// A regular n-gon outline about the z axis whose side k (k = 0..n-1) faces azimuth
// k * 360/n deg, sized corner to corner (the diameter of its circumscribed circle, so the
// stone passes a round hole of that size) or flat to flat (a square's side). Fixed by the
// design, not fitted: the number of sides fixes the facet set.
struct RegularOutline {
  int sides = 4;
  bool sized_corner_to_corner = false;

  double side_azimuth_rad(int k) const { return 2.0 * kPi * k / sides; }

  // The distance from the z axis to each side of an outline of width size_mm.
  template <typename T>
  T apothem_mm(const T& size_mm) const {
    return sized_corner_to_corner ? T(size_mm * 0.5 * std::cos(kPi / sides)) : T(size_mm * 0.5);
  }
};

namespace cut_detail {

template <typename T>
Vec3<T> point_at(double azimuth_rad, const T& radius_mm, const T& z_mm) {
  return Vec3<T>(radius_mm * std::cos(azimuth_rad), radius_mm * std::sin(azimuth_rad), z_mm);
}

// The plane whose outward normal is tilted by tilt_rad from +z (upward = true) or from -z
// toward the horizontal direction at azimuth_rad, through the point at radius_mm from the z
// axis in that direction and at height z_mm. The azimuth is a structural constant (k * 45 deg
// ...), hence double. The distance is written as sin(tilt) radius +- cos(tilt) z rather than
// normal . point, so that every facet of a tier gets the same distance bits and planes that
// meet on the z axis (a pointed culet) meet there exactly.
template <typename T>
Plane<T> tilted_plane(double azimuth_rad, const T& tilt_rad, bool upward, const T& radius_mm,
                      const T& z_mm) {
  using std::cos;
  using std::sin;
  const T s = sin(tilt_rad);
  const T c = cos(tilt_rad);
  Plane<T> plane;
  plane.normal = Vec3<T>(s * std::cos(azimuth_rad), s * std::sin(azimuth_rad), upward ? c : -c);
  plane.distance_mm = upward ? T(s * radius_mm + c * z_mm) : T(s * radius_mm - c * z_mm);
  return plane;
}

// A horizontal (upward = true: normal +z) or vertical-facing plane at a height.
template <typename T>
Plane<T> horizontal_plane(const T& z_mm, bool upward) {
  Plane<T> plane;
  plane.normal = Vec3<T>(T(0.0), T(0.0), T(upward ? 1.0 : -1.0));
  plane.distance_mm = upward ? z_mm : -z_mm;
  return plane;
}

// A vertical plane facing azimuth_rad at distance_mm from the z axis.
template <typename T>
Plane<T> vertical_plane(double azimuth_rad, const T& distance_mm) {
  Plane<T> plane;
  plane.normal = Vec3<T>(T(std::cos(azimuth_rad)), T(std::sin(azimuth_rad)), T(0.0));
  plane.distance_mm = distance_mm;
  return plane;
}

// The plane through three points listed counter-clockwise as seen from outside the solid,
// so that (b - a) x (c - a) points outward. The points of a facet are distinct by
// construction, so the squared norm is strictly positive and sqrt is Jet-safe.
template <typename T>
Plane<T> plane_through(const Vec3<T>& a, const Vec3<T>& b, const Vec3<T>& c) {
  using std::sqrt;
  const Vec3<T> cross = (b - a).cross(c - a);
  Plane<T> plane;
  plane.normal = cross / sqrt(cross.squaredNorm());
  plane.distance_mm = plane.normal.dot(a);
  return plane;
}

}  // namespace cut_detail
}  // namespace facetlab::forward
