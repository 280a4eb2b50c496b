#pragma once

// Rays from a rounded stone edge (thesis ch. 8.3): the edge between facets a and b is a
// surface whose normal turns, about the edge direction e, from facet a's normal to facet b's.
// A ray meeting the edge where the normal is n(alpha) reflects or refracts as off a plane
// with that normal, so the edge rays of one incident direction lie on a cone about e
// (eq. 8.4-8.6: e . v_out = eta_12 e . v_in, eta_12 = 1 for a reflection).

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace facetlab::forward {

// The normal sweep n(alpha) = cos(alpha) n_a + sin(alpha) m, alpha in [0, turn_rad], from
// facet a's outward normal to facet b's; m is the unit part of n_b perpendicular to n_a.
// e = n_a x n_b / |n_a x n_b| is the edge direction, and dn/dalpha = e x n.
struct EdgeTurn {
  Eigen::Vector3d n_a = Eigen::Vector3d::UnitX();
  Eigen::Vector3d m = Eigen::Vector3d::UnitY();
  Eigen::Vector3d e = Eigen::Vector3d::UnitZ();
  double turn_rad = 0.0;

  Eigen::Vector3d normal(double alpha_rad) const;
  Eigen::Vector3d normal_derivative(double alpha_rad) const;  // dn/dalpha
};

// False (leaving *turn untouched) for parallel or anti-parallel normals: no edge.
bool make_edge_turn(const Eigen::Vector3d& n_a, const Eigen::Vector3d& n_b, EdgeTurn* turn);

// One interface event of a ray along a path: reflection ('R') or transmission ('T') at a
// plane with outward unit normal `normal`, from inside the stone (index n_stone, outside 1)
// or from outside.
struct EdgeEvent {
  char kind = 'T';
  bool from_inside = true;
};

// The outgoing unit direction of `event` for the unit direction v at a plane with outward
// unit normal n; nullopt when a transmission is totally reflected.
std::optional<Eigen::Vector3d> event_direction(const Eigen::Vector3d& v, const Eigen::Vector3d& n,
                                               const EdgeEvent& event, double n_stone);

// The derivative of event_direction for a change dv of the (unit) incident direction and dn
// of the (unit) normal: the linearised vector Snell law (eq. 5.4). Requires no total
// reflection at (v, n).
Eigen::Vector3d event_direction_derivative(const Eigen::Vector3d& v, const Eigen::Vector3d& dv,
                                           const Eigen::Vector3d& n, const Eigen::Vector3d& dn,
                                           const EdgeEvent& event, double n_stone);

// Fraction of the flux that an event passes on (unpolarised Fresnel reflectance or
// transmittance), 0 for a totally reflected transmission.
double event_flux_fraction(const Eigen::Vector3d& v, const Eigen::Vector3d& n,
                           const EdgeEvent& event, double n_stone);

// Radius of curvature (mm) of an edge's cross-section at the fraction s in [0, 1] of its
// turn from facet a to facet b: 1 / curvature, with curvature linear between evenly spaced
// samples, or a constant radius when there are no samples. The flux an edge sends into a
// turn d alpha is proportional to this radius (thesis ch. 8.5.1: intensity follows the
// inverse curvature).
double edge_radius_mm(double constant_radius_mm, const std::vector<double>& curvature_per_mm,
                      double s);

}  // namespace facetlab::forward
