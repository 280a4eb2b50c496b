#pragma once

// Shared helpers of the parametric cut tests (tests/forward/cuts_*_test.cc): making a cut in
// crown glass, its solid, and the checks that a solid is closed and whole.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/stone_geometry.h"

namespace facetlab::forward::test {

using Params = std::map<std::string, double>;

Material glass();  // crown_glass

Stone cut(const std::string& type, const Params& parameters = {});

StoneGeometry geometry(const Stone& stone);

const Facet& facet_named(const Stone& stone, const std::string& name);

// Angle of a normal from +z, in degrees; atan2 keeps full precision near 0 and 90 deg.
double tilt_from_up_deg(const Eigen::Vector3d& n);

// Area of a regular polygon with `sides` sides and apothem a: sides * a^2 * tan(pi / sides)
// (sides triangles of height a and base 2 a tan(pi / sides)).
double regular_polygon_area_by_apothem(int sides, double apothem_mm);

// Distinct vertices when points closer than tolerance count as one: floating-point planes
// that meet in one point of the design (a table corner: table, bezel and two stars) give
// CGAL vertices a few 1e-16 mm apart.
std::vector<Eigen::Vector3d> clustered(const std::vector<Eigen::Vector3d>& points,
                                       double tolerance_mm);

// A cut's solid: every facet bounds it in an area, and the surface, with vertices a few
// rounding errors apart merged, is a closed polyhedron with V - E + F = 2 (Euler, convex
// polyhedron) and F = the number of facets.
void expect_closed_solid(const Stone& stone, size_t facet_count, const std::string& label);

// make_cut's InputError message, or "(no error)".
std::string error_of(const std::string& type, const Params& parameters,
                     const Material& material = glass());

}  // namespace facetlab::forward::test
