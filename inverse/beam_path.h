#pragma once

// One ray along a fixed facet path (thesis ch. 6: a leaf of the beam tree is a sequence of
// facets and events), templated on the scalar so the fit differentiates it with ceres::Jet.
// The optics are forward/optics/snell.h's, the very functions the tracer uses; this file
// only adds the ray-plane steps between them (forward/optics/ray_plane.h).
//
// Events follow the tracer (forward/trace_result.h): "R" is a reflection off the stone from
// outside; otherwise "T", then one "R" per internal reflection, then "T" out. The path holds
// one facet per event.

#include <ceres/rotation.h>

#include <string>
#include <vector>

#include "forward/cuts/plane.h"
#include "forward/optics/ray_plane.h"
#include "forward/optics/snell.h"
#include "forward/stone.h"
#include "util/vec.h"

namespace facetlab::inverse {

template <typename T>
struct Ray {
  Vec3<T> origin_in_rig;
  Vec3<T> direction_in_rig;  // unit
};

template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// A photo's rig_from_stone rotation: the seat's angle-axis rotation (rad; the
// parameterisation ceres::AngleAxisToRotationMatrix differentiates smoothly through zero)
// after the constant base rotation of the seat. One matrix per evaluation, so that each
// event of a path costs a matrix-vector product, not an angle-axis rotation with its sine
// and cosine.
template <typename T>
Mat3<T> rig_from_stone_rotation(const Eigen::Matrix3d& base_rotation, const T* seat_aa) {
  Mat3<T> seat;
  ceres::AngleAxisToRotationMatrix(seat_aa, ceres::ColumnMajorAdapter3x3(seat.data()));
  // A product of Jets and doubles (ceres/jet.h lets Eigen mix them): the base rotation is a
  // constant, so casting it to Jets would only multiply zero derivatives.
  return seat * base_rotation;
}

// A facet plane carried by a stone pose: x_in_rig = R x_in_stone + t, so the normal turns
// by R and the distance gains n_rig . t.
template <typename T>
forward::Plane<T> plane_in_rig(const forward::Plane<T>& plane_in_stone,
                               const Mat3<T>& rig_from_stone_rotation,
                               const Vec3<T>& rig_from_stone_t_mm) {
  forward::Plane<T> plane;
  plane.normal = rig_from_stone_rotation * plane_in_stone.normal;
  plane.distance_mm = plane_in_stone.distance_mm + plane.normal.dot(rig_from_stone_t_mm);
  return plane;
}

// Moves the ray's origin to its crossing with the plane. False when the ray runs along the
// plane or the crossing lies behind it (the path cannot be followed by this ray).
template <typename T>
bool advance_to_plane(const forward::Plane<T>& plane, Ray<T>* ray) {
  T s;
  if (!forward::ray_plane_parameter(plane.normal, plane.distance_mm, ray->origin_in_rig,
                                    ray->direction_in_rig, &s)) {
    return false;
  }
  ray->origin_in_rig += s * ray->direction_in_rig;
  return true;
}

// One event of a path: the ray moves to the facet's plane (rig frame) and reflects ('R') or
// refracts ('T') there; `inside` says whether it meets the facet from inside the stone. False
// when the step is impossible: a refraction in total internal reflection, a crossing behind
// the ray, or an unknown event.
template <typename T>
bool cross_facet(const forward::Plane<T>& plane_in_rig, char event, bool inside, const T& n_stone,
                 Ray<T>* ray) {
  if (!advance_to_plane(plane_in_rig, ray)) return false;
  if (event == 'R') {
    ray->direction_in_rig = forward::Reflect(ray->direction_in_rig, plane_in_rig.normal);
    return true;
  }
  if (event != 'T') return false;
  const T n_outside(1.0);
  Vec3<T> transmitted;
  const bool ok = inside ? forward::Refract(ray->direction_in_rig, plane_in_rig.normal, n_stone,
                                            n_outside, &transmitted)
                         : forward::Refract(ray->direction_in_rig, plane_in_rig.normal, n_outside,
                                            n_stone, &transmitted);
  if (!ok) return false;
  ray->direction_in_rig = transmitted;
  return true;
}

// Whether a path has events and one facet for each.
inline bool one_facet_per_event(const std::vector<int>& path, const std::string& events) {
  return !path.empty() && path.size() == events.size();
}

// Whether path/events describe a path over `facet_count` facets: one known facet per event.
inline bool well_formed_path(const std::vector<int>& path, const std::string& events,
                             std::size_t facet_count) {
  if (!one_facet_per_event(path, events)) return false;
  for (int facet : path)
    if (facet < 0 || facet >= static_cast<int>(facet_count)) return false;
  return true;
}

// Follows the ray through path/events with the planes in the rig frame (indexed by facet).
// On success the ray leaves the last facet: origin on it, direction the exit direction.
// False when a step is impossible (cross_facet) or the path is malformed.
template <typename T>
bool follow_path(const std::vector<forward::Plane<T>>& planes_in_rig, const std::vector<int>& path,
                 const std::string& events, const T& n_stone, Ray<T>* ray) {
  if (!well_formed_path(path, events, planes_in_rig.size())) return false;
  for (std::size_t k = 0; k < path.size(); ++k) {
    // The first event meets the stone from outside.
    if (!cross_facet(planes_in_rig[path[k]], events[k], k > 0, n_stone, ray)) return false;
  }
  return true;
}

// The ray that left a beam's exit point traced backwards: it enters through the exit facet,
// reflects in reverse order and leaves through the entry facet, travelling against the
// input beam (Snell's law and reflection are reversible). Used in double to find which input
// ray ends at a given exit point. The ray starts `back_off_mm` outside the exit point.
template <typename T>
bool follow_path_backwards(const std::vector<forward::Plane<T>>& planes_in_rig,
                           const std::vector<int>& path, const std::string& events,
                           const T& n_stone, const Vec3<T>& exit_point_in_rig,
                           const Vec3<T>& exit_direction_in_rig, double back_off_mm, Ray<T>* ray) {
  const std::vector<int> reversed_path(path.rbegin(), path.rend());
  const std::string reversed_events(events.rbegin(), events.rend());
  ray->origin_in_rig = exit_point_in_rig + T(back_off_mm) * exit_direction_in_rig;
  ray->direction_in_rig = -exit_direction_in_rig;
  return follow_path(planes_in_rig, reversed_path, reversed_events, n_stone, ray);
}

// A stone's facets as templated planes (stone frame).
inline std::vector<forward::Plane<double>> stone_planes(const forward::Stone& stone) {
  std::vector<forward::Plane<double>> planes;
  planes.reserve(stone.facets.size());
  for (const forward::Facet& facet : stone.facets)
    planes.push_back({facet.normal_in_stone, facet.distance_mm});
  return planes;
}

}  // namespace facetlab::inverse
