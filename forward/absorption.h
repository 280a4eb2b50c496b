#pragma once

// Beer's-law absorption of an elementary beam (thesis ch. 7.3, eq. 7.11-7.33): the flux
// factor of a beam whose rays travel different lengths through the absorbing stone.
//
// After rectification (thesis Fig. 7.4) the beam is a prism over its convex cross-section
// polygon (x, y in mm, in any 2D frame of the perpendicular cross-section), and the path
// length in the stone is linear, d(x, y) = a x + b y + c (mm). The Stokes vector of the
// exiting flux is (product of Mueller matrices) s0 times
//   elementary_beam_transmission = double integral over the polygon of exp(-beta d) dS
// (eq. 7.14), in mm^2; divided by the polygon's area it is the mean transmission.
// docs/optics.md explains the numerically stable evaluation used here.

#include <vector>

#include <Eigen/Core>

namespace facetlab::forward {

// d(x, y) = a x + b y + c: the path length in the absorbing medium (mm) of the ray through
// (x, y) of the cross-section.
struct PathLengthPlane {
  double a = 0.0;  // mm per mm
  double b = 0.0;  // mm per mm
  double c = 0.0;  // mm

  double at(const Eigen::Vector2d& point_mm) const {
    return a * point_mm.x() + b * point_mm.y() + c;
  }
};

// Least-squares plane through (vertex, path length) pairs. A beam that crosses planar
// facets has path lengths exactly linear in (x, y), so for >= 3 non-collinear vertices the
// fit reproduces them to rounding. Collinear or repeated vertices (a degenerate, zero-area
// beam) give the minimum-norm fit. Throws InputError when the counts differ or are zero,
// or a value is not finite.
PathLengthPlane fit_path_length_plane(const std::vector<Eigen::Vector2d>& polygon_mm,
                                      const std::vector<double>& path_lengths_mm);

// The double integral of exp(-beta_per_mm (a x + b y + c)) over the convex polygon
// (vertices in order, either orientation), in mm^2. beta = 0 gives the polygon's area (eq.
// 7.21). Fewer than 3 vertices give 0. Throws InputError for a negative or non-finite beta
// or non-finite coefficients. Underflows gracefully to 0 for huge beta * d; it can overflow
// only when beta times the smallest path length is below about -700 (negative lengths).
double elementary_beam_transmission(const std::vector<Eigen::Vector2d>& polygon_mm, double a,
                                    double b, double c, double beta_per_mm);

// The same, with the path lengths given at the polygon's vertices (exactly what the
// integral depends on, as d is linear).
double elementary_beam_transmission_from_vertex_lengths(
    const std::vector<Eigen::Vector2d>& polygon_mm, const std::vector<double>& path_lengths_mm,
    double beta_per_mm);

// Area of the polygon in mm^2 (eq. 7.21, absolute value).
double polygon_area_mm2(const std::vector<Eigen::Vector2d>& polygon_mm);

// phi(z) = (exp(z) - 1) / z = exp[0, z] (first divided difference of exp), phi(0) = 1,
// accurate to rounding for every z (expm1).
double exp_phi1(double z);

// Second divided difference exp[w0, w1, w2] of the exponential, symmetric in its
// arguments, = integral of exp(l0 w0 + l1 w1 + l2 w2) over the unit simplex
// (Hermite-Genocchi); exp[w, w, w] = exp(w) / 2. Accurate to a few ulps for all
// arguments, including coincident and nearly coincident ones.
double exp_divided_difference2(double w0, double w1, double w2);

}  // namespace facetlab::forward
