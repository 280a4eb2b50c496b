#pragma once

// Where a ray origin + s direction meets a plane, templated on the scalar (double or
// ceres::Jet): the one intersection behind a beam path's facet crossings and a rig's plane
// screen.

#include "util/vec.h"

namespace facetlab::forward {

// Crossings this far behind the origin (mm) still count: a path's next facet plane can meet
// the ray at its origin (on the previous facet, at their common edge) up to rounding.
inline constexpr double kRayPlaneBehindToleranceMm = 1e-9;

// The ray parameter s (mm for a unit direction) of the crossing from origin_to_plane_mm =
// normal . (point on the plane - origin) and along = normal . direction. False, leaving *s
// untouched, when the ray runs along the plane, a value is not a number, or the crossing
// lies more than kRayPlaneBehindToleranceMm behind the origin.
template <typename T>
bool ray_plane_parameter(const T& origin_to_plane_mm, const T& along, T* s) {
  if (!(along > T(0.0)) && !(along < T(0.0))) return false;
  const T crossing = origin_to_plane_mm / along;
  if (!(crossing >= T(-kRayPlaneBehindToleranceMm))) return false;
  *s = crossing;
  return true;
}

// The plane normal . x = distance_mm (a facet plane).
template <typename T>
bool ray_plane_parameter(const Vec3<T>& normal, const T& distance_mm, const Vec3<T>& origin,
                         const Vec3<T>& direction, T* s) {
  return ray_plane_parameter(T(distance_mm - normal.dot(origin)), T(normal.dot(direction)), s);
}

// The plane through point_on_plane with the given normal (a screen).
template <typename T>
bool ray_plane_parameter_through_point(const Vec3<T>& point_on_plane, const Vec3<T>& normal,
                                       const Vec3<T>& origin, const Vec3<T>& direction, T* s) {
  return ray_plane_parameter(T((point_on_plane - origin).dot(normal)), T(direction.dot(normal)), s);
}

}  // namespace facetlab::forward
