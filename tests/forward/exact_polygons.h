#pragma once

// Exact references for the 2D polygon code (forward/polygon2.h, forward/beam_split.h):
// CGAL's Boolean set operations and convex hull on an exact rational kernel, with no
// interval filter, so no dependence on the FPU rounding mode that CGAL's filtered kernels
// need. Input doubles are taken exactly as rationals; each result is rounded once, at the
// end. CGAL is compiled here alone, in exact_polygons.cc: its templates took more compile
// time than any test file, once in each test that used them.

#include <Eigen/Core>
#include <vector>

namespace facetlab::forward::test {

// The area of a intersected with b; each a simple polygon, counter-clockwise.
double exact_intersection_area(const std::vector<Eigen::Vector2d>& a,
                               const std::vector<Eigen::Vector2d>& b);

// The area of a simple polygon, positive when counter-clockwise.
double exact_area(const std::vector<Eigen::Vector2d>& polygon);

// The convex hull of the points, counter-clockwise, without collinear points. Its vertices
// are input points, so they come back exactly.
std::vector<Eigen::Vector2d> exact_convex_hull(const std::vector<Eigen::Vector2d>& points);

}  // namespace facetlab::forward::test
