#include "tests/forward/exact_polygons.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/convex_hull_2.h>

#include <iterator>

namespace facetlab::forward::test {
namespace {

using Kernel = CGAL::Simple_cartesian<CGAL::Exact_rational>;
using ExactPolygon = CGAL::Polygon_2<Kernel>;
using ExactPolygonWithHoles = CGAL::Polygon_with_holes_2<Kernel>;

ExactPolygon exact_polygon(const std::vector<Eigen::Vector2d>& vertices) {
  ExactPolygon out;
  for (const Eigen::Vector2d& v : vertices) out.push_back(Kernel::Point_2(v.x(), v.y()));
  return out;
}

}  // namespace

double exact_intersection_area(const std::vector<Eigen::Vector2d>& a,
                               const std::vector<Eigen::Vector2d>& b) {
  std::vector<ExactPolygonWithHoles> pieces;
  CGAL::intersection(exact_polygon(a), exact_polygon(b), std::back_inserter(pieces));
  CGAL::Exact_rational total = 0;
  for (const ExactPolygonWithHoles& piece : pieces) {
    total += piece.outer_boundary().area();
    // Holes run clockwise: their areas are negative.
    for (auto hole = piece.holes_begin(); hole != piece.holes_end(); ++hole) total += hole->area();
  }
  return CGAL::to_double(total);
}

double exact_area(const std::vector<Eigen::Vector2d>& polygon) {
  return CGAL::to_double(exact_polygon(polygon).area());
}

std::vector<Eigen::Vector2d> exact_convex_hull(const std::vector<Eigen::Vector2d>& points) {
  std::vector<Kernel::Point_2> exact_points, hull;
  for (const Eigen::Vector2d& p : points) exact_points.emplace_back(p.x(), p.y());
  CGAL::convex_hull_2(exact_points.begin(), exact_points.end(), std::back_inserter(hull));
  std::vector<Eigen::Vector2d> out;
  for (const Kernel::Point_2& p : hull)
    out.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()));
  return out;
}

}  // namespace facetlab::forward::test
