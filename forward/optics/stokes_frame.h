#pragma once

// Stokes reference frames and the one-call interface event (thesis eq. 5.28-5.30), templated
// on the scalar type (double or ceres::Jet).
//
// A polarised beam carries its frame: the unit propagation direction k and a unit s-axis
// perpendicular to it; p = k x s completes the right-handed frame (s, p, k) in which its
// Stokes vector is written (mueller.h). At a facet the Stokes vector is rotated into the
// plane of incidence, whose s-axis s_poi = normalise(k x n_outward) is perpendicular to the
// incident, reflected and transmitted directions alike; the outgoing beams keep s_poi as
// their s-axis (the thesis's rotation back, R(-omega) in eq. 5.28, is left to whoever needs
// the Stokes vector in another frame: express_in_s_axis). At normal incidence the plane of
// incidence is undefined and the incoming s-axis is kept (omega = 0). Sign conventions are
// written once in docs/optics.md.

#include <cmath>

#include "forward/optics/mueller.h"

namespace facetlab::forward {

// |k x n|^2 at or below this (sin theta_i <= 1e-15) counts as normal incidence.
inline constexpr double kNormalIncidenceSin2 = 1e-30;

template <typename T>
struct StokesFrame {
  Vec3<T> direction;  // unit propagation direction k
  Vec3<T> s_axis;     // unit, perpendicular to direction

  Vec3<T> p_axis() const { return direction.cross(s_axis); }
};

// A deterministic unit s-axis perpendicular to the unit direction, for beams that start
// without one (unpolarised input, where any frame is as good as another).
template <typename T>
Vec3<T> default_s_axis(const Vec3<T>& direction) {
  using std::sqrt;
  // Cross with the coordinate axis least aligned with the direction: |k x e| >= sqrt(2/3).
  const T ax = direction(0) < T(0.0) ? T(-direction(0)) : direction(0);
  const T ay = direction(1) < T(0.0) ? T(-direction(1)) : direction(1);
  const T az = direction(2) < T(0.0) ? T(-direction(2)) : direction(2);
  Vec3<T> axis = Vec3<T>::Zero();
  if (ax <= ay && ax <= az) {
    axis(0) = T(1.0);
  } else if (ay <= az) {
    axis(1) = T(1.0);
  } else {
    axis(2) = T(1.0);
  }
  const Vec3<T> s = direction.cross(axis);
  return s / sqrt(s.squaredNorm());
}

// The s-axis of the plane of incidence, normalise(direction x normal); at normal incidence,
// where that plane is undefined, fallback_s_axis (the incoming beam's s-axis).
template <typename T>
Vec3<T> plane_of_incidence_s_axis(const Vec3<T>& direction, const Vec3<T>& normal,
                                  const Vec3<T>& fallback_s_axis) {
  using std::sqrt;
  const Vec3<T> s = direction.cross(normal);
  const T sin2 = s.squaredNorm();
  if (!(sin2 > T(kNormalIncidenceSin2))) return fallback_s_axis;
  return s / sqrt(sin2);
}

// The rotation about the beam that takes frame.s_axis to new_s_axis (both perpendicular to
// frame.direction): omega > 0 turns s toward p = k x s, i.e. counter-clockwise seen with
// the beam coming toward the viewer (right-hand rule about k).
template <typename T>
struct FrameRotation {
  T cos_omega = T(1.0);
  T sin_omega = T(0.0);

  T omega() const {
    using std::atan2;
    return atan2(sin_omega, cos_omega);
  }
  Mat4<T> mueller() const { return mueller_rotation(cos_omega, sin_omega); }
};

template <typename T>
FrameRotation<T> frame_rotation(const StokesFrame<T>& frame, const Vec3<T>& new_s_axis) {
  using std::sqrt;
  FrameRotation<T> rotation;
  const T c = new_s_axis.dot(frame.s_axis);
  const T s = new_s_axis.dot(frame.p_axis());
  // Normalising (c, s) removes the rounding of the input vectors' lengths; the norm is 1
  // up to rounding whenever new_s_axis is perpendicular to the direction.
  const T norm = sqrt(c * c + s * s);
  rotation.cos_omega = c / norm;
  rotation.sin_omega = s / norm;
  return rotation;
}

// The same polarisation state written in the frame with s-axis new_s_axis (same direction).
template <typename T>
Vec4<T> express_in_s_axis(const Vec4<T>& stokes, const StokesFrame<T>& frame,
                          const Vec3<T>& new_s_axis) {
  return frame_rotation(frame, new_s_axis).mueller() * stokes;
}

// One outgoing beam of an interface event. mueller maps the incoming Stokes vector (in the
// incoming frame) to stokes (in this beam's frame): it includes the rotation R(omega).
template <typename T>
struct OutgoingBeam {
  Vec3<T> direction = Vec3<T>::Zero();
  Vec3<T> s_axis = Vec3<T>::Zero();
  Mat4<T> mueller = Mat4<T>::Zero();
  Vec4<T> stokes = Vec4<T>::Zero();
};

template <typename T>
struct InterfaceResult {
  bool total_reflection = false;  // no transmitted beam (transmitted is all zero)
  FrameRotation<T> rotation;      // incoming s-axis -> plane-of-incidence s-axis
  FresnelResult<T> fresnel;
  OutgoingBeam<T> reflected;
  OutgoingBeam<T> transmitted;
};

// The geometry of an interface event: the incident side and the indices on both sides.
template <typename T>
struct IncidenceGeometry {
  Vec3<T> n_toward_incident;  // unit normal on the incident side
  T cos_incident;
  T n_incident, n_transmitted;
};

// The side of incidence is taken from the sign of direction . normal_outward (> 0 means
// the beam is inside, heading out); from_inside chooses which index is n1. A caller passes
// a from_inside that agrees with that sign (in a convex stone it always does).
template <typename T>
IncidenceGeometry<T> incidence_geometry(const Vec3<T>& direction, const Vec3<T>& normal_outward,
                                        const T& n_inside, const T& n_outside, bool from_inside) {
  const IncidentSide<T> side = incident_side(direction, normal_outward);
  IncidenceGeometry<T> g;
  g.n_toward_incident = side.n_toward_incident;
  g.cos_incident = side.cos_incident;
  g.n_incident = from_inside ? n_inside : n_outside;
  g.n_transmitted = from_inside ? n_outside : n_inside;
  return g;
}

// One interface event of a polarised beam (direction, s_axis, stokes) at a facet with
// outward unit normal normal_outward between the stone (n_inside) and its surroundings
// (n_outside). Returns the reflected beam and, unless totally reflected, the transmitted
// one, each with its direction, s-axis (that of the plane of incidence), Mueller matrix
// M R(omega) and Stokes vector. S0 of the two outgoing beams sums to the incoming S0.
template <typename T>
InterfaceResult<T> interact(const Vec3<T>& direction, const Vec3<T>& s_axis, const Vec4<T>& stokes,
                            const Vec3<T>& normal_outward, const T& n_inside, const T& n_outside,
                            bool from_inside) {
  const IncidenceGeometry<T> g =
      incidence_geometry(direction, normal_outward, n_inside, n_outside, from_inside);
  InterfaceResult<T> result;
  result.fresnel = fresnel(g.cos_incident, g.n_incident, g.n_transmitted);
  result.total_reflection = result.fresnel.total_reflection;

  const StokesFrame<T> incoming{direction, s_axis};
  const Vec3<T> s_poi = plane_of_incidence_s_axis(direction, normal_outward, s_axis);
  result.rotation = frame_rotation(incoming, s_poi);
  const Mat4<T> into_plane = result.rotation.mueller();
  const Vec4<T> stokes_in_plane = into_plane * stokes;

  OutgoingBeam<T>& r = result.reflected;
  r.direction = Reflect(direction, normal_outward);
  r.s_axis = s_poi;
  r.mueller = mueller_reflection(result.fresnel) * into_plane;
  r.stokes = mueller_reflection(result.fresnel) * stokes_in_plane;

  if (!result.total_reflection) {
    OutgoingBeam<T>& t = result.transmitted;
    t.direction =
        refracted_direction(direction, g.n_toward_incident, T(g.n_incident / g.n_transmitted),
                            g.cos_incident, result.fresnel.cos_transmitted);
    t.s_axis = s_poi;
    t.mueller = mueller_transmission(result.fresnel) * into_plane;
    t.stokes = mueller_transmission(result.fresnel) * stokes_in_plane;
  }
  return result;
}

// The fluxes of an interface event for scenes without polarisation: every beam is treated
// as unpolarised at every interface, which is what "polarisation off" means (after one
// reflection real light is partly polarised, so multi-bounce fluxes differ from the
// polarised model). R = (R_s + R_p) / 2 and T = (T_s + T_p) / 2 are fresnel.h's, so T keeps
// its relative precision at grazing incidence (1 - R would not) and R + T rounds to 1.
template <typename T>
struct UnpolarisedEvent {
  T reflectance = T(0.0);                      // flux fractions, sum to 1
  T transmittance = T(0.0);                    // 0 under total reflection
  Vec4<T> reflected_stokes = Vec4<T>::Zero();  // (flux R, 0, 0, 0)
  Vec4<T> transmitted_stokes = Vec4<T>::Zero();
  Mat4<T> reflected_mueller = Mat4<T>::Zero();  // R in the (0, 0) entry only
  Mat4<T> transmitted_mueller = Mat4<T>::Zero();
};

template <typename T>
UnpolarisedEvent<T> unpolarised_event(const InterfaceResult<T>& event, const T& flux_w) {
  UnpolarisedEvent<T> u;
  u.reflectance = event.fresnel.reflectance_unpolarised();
  u.transmittance = event.fresnel.transmittance_unpolarised();
  u.reflected_stokes(0) = flux_w * u.reflectance;
  u.transmitted_stokes(0) = flux_w * u.transmittance;
  u.reflected_mueller(0, 0) = u.reflectance;
  u.transmitted_mueller(0, 0) = u.transmittance;
  return u;
}

}  // namespace facetlab::forward
