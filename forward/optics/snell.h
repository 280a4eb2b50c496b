#pragma once

// Vector form of Snell's law (thesis eq. 5.4-5.7), templated on the scalar type so that the
// same code runs with double in the tracer and with ceres::Jet in the fit. Conventions are
// in docs/optics.md: directions are unit propagation vectors, a facet's normal is its
// outward unit normal (pointing out of the stone), and both functions accept a direction
// arriving from either side of the facet.

#include <cmath>

#include <Eigen/Core>

#include <Eigen/Geometry>  // cross()
#include "util/vec.h"

namespace facetlab::forward {

// Arguments at or below this are treated as exactly zero by guarded_sqrt.
inline constexpr double kGuardedSqrtFloor = 1e-300;

// sqrt(x) for x >= 0 that never evaluates sqrt at 0: a ceres::Jet has an infinite (and,
// multiplied by a zero dual part, NaN) derivative there. At the critical angle and at
// grazing incidence the true derivative is infinite anyway; this returns the value 0 with a
// zero derivative instead, so a fit sees a finite (one-sided, flat) gradient. Negative
// arguments (rounding below 0) also give 0. The value error is below 1e-150.
template <typename T>
T guarded_sqrt(const T& x) {
  using std::sqrt;
  if (x > T(kGuardedSqrtFloor)) return sqrt(x);
  return T(0.0);
}

// cos^2 of the transmitted angle for cos(theta_i) and the indices on the incident (n_i)
// and far (n_o) side; <= 0 means total internal reflection. Written as
// n_o^2 cos^2 theta_t = n_o^2 - n_i^2 sin^2 theta_i = (n_o - n_i)(n_o + n_i) + n_i^2 cos^2 theta_i
// so it keeps its relative precision when cos theta_t is small from outside (grazing,
// n_i ~ n_o); near the critical angle the cancellation is that of the problem itself.
// Every caller that decides about total internal reflection goes through this one
// function, so the direction (Refract) and the Fresnel coefficients agree on the regime.
template <typename T>
T cos2_transmitted(const T& cos_incident, const T& n_i, const T& n_o) {
  return ((n_o - n_i) * (n_o + n_i) + n_i * n_i * cos_incident * cos_incident) / (n_o * n_o);
}

// Mirror image of the direction v in the plane with unit normal n (either orientation):
// v_r = v - 2 (v.n) n, eq. 5.4 with eta_i = eta_o and sigma = -1 in eq. 5.5.
template <typename T>
Vec3<T> Reflect(const Vec3<T>& v, const Vec3<T>& n) {
  return v - T(2.0) * v.dot(n) * n;
}

// The transmitted direction for a ray with unit direction v, given cos(theta_i) >= 0 and
// cos(theta_t) >= 0 and the unit normal n_toward_incident on the incident side
// (v . n_toward_incident = -cos_incident). Satisfies eq. 5.4 and eq. 5.5 with sigma = +1.
template <typename T>
Vec3<T> refracted_direction(const Vec3<T>& v, const Vec3<T>& n_toward_incident, const T& eta_ratio,
                            const T& cos_incident, const T& cos_transmitted) {
  return eta_ratio * v + (eta_ratio * cos_incident - cos_transmitted) * n_toward_incident;
}

// The side a beam arrives from: the facet's unit normal turned toward the incident side
// and cos(theta_i) >= 0, for a unit direction v and a unit normal n of either orientation.
template <typename T>
struct IncidentSide {
  Vec3<T> n_toward_incident;
  T cos_incident;
};

template <typename T>
IncidentSide<T> incident_side(const Vec3<T>& v, const Vec3<T>& n) {
  IncidentSide<T> side{n, T(-v.dot(n))};
  if (side.cos_incident < T(0.0)) {  // v arrives on the side n points away from
    side.cos_incident = -side.cos_incident;
    side.n_toward_incident = -n;
  }
  return side;
}

// pbrt-style refraction: v is the unit propagation direction in the medium of index eta_i,
// n the facet's unit normal of either orientation (the outward normal in facetlab), and
// eta_o the index on the far side. Returns false on total internal reflection and leaves
// *v_t untouched; otherwise writes the unit transmitted direction. Exactly at the critical
// angle (cos^2 theta_t == 0) the ray is totally reflected.
template <typename T>
bool Refract(const Vec3<T>& v, const Vec3<T>& n, const T& eta_i, const T& eta_o, Vec3<T>* v_t) {
  const IncidentSide<T> side = incident_side(v, n);
  const T cos2_t = cos2_transmitted(side.cos_incident, eta_i, eta_o);
  if (!(cos2_t > T(0.0))) return false;
  const T cos_transmitted = guarded_sqrt(cos2_t);
  *v_t = refracted_direction(v, side.n_toward_incident, T(eta_i / eta_o), side.cos_incident,
                             cos_transmitted);
  return true;
}

}  // namespace facetlab::forward
