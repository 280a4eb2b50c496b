// compute_geometry finds the solid's corners, and which facets meet at each, from a dual
// convex hull it builds itself (exact_corners in forward/stone_geometry.cc). The reference
// here is CGAL's own halfspace_intersection_3 on the exact kernel, with every facet tested
// against every corner exactly (Plane_3::has_on): how compute_geometry did it before, at
// fifteen times the cost on a brilliant off its design.

#include <CGAL/Convex_hull_3/dual/halfspace_intersection_3.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/material.h"
#include "forward/stone_geometry.h"
#include "tests/forward/test_stones.h"

namespace facetlab::forward {
namespace {

using Exact = CGAL::Exact_predicates_exact_constructions_kernel;

struct ReferenceSolid {
  std::vector<Eigen::Vector3d> corners;    // distinct exact corners, rounded
  std::vector<std::vector<int>> on_plane;  // per facet; empty for a copy of an earlier facet
};

// inside: a point strictly inside every facet.
ReferenceSolid reference_solid(const std::vector<Facet>& facets, const Eigen::Vector3d& inside) {
  std::vector<Exact::Plane_3> planes;
  for (const Facet& f : facets)
    planes.emplace_back(f.normal_in_stone.x(), f.normal_in_stone.y(), f.normal_in_stone.z(),
                        -f.distance_mm);
  CGAL::Surface_mesh<Exact::Point_3> solid;
  CGAL::halfspace_intersection_3(planes.begin(), planes.end(), solid,
                                 Exact::Point_3(inside.x(), inside.y(), inside.z()));
  std::set<Exact::Point_3> distinct;
  for (auto v : solid.vertices()) distinct.insert(solid.point(v));
  ReferenceSolid reference;
  reference.on_plane.resize(facets.size());
  for (const Exact::Point_3& p : distinct) {
    const int index = static_cast<int>(reference.corners.size());
    reference.corners.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                                   CGAL::to_double(p.z()));
    for (std::size_t i = 0; i < facets.size(); ++i) {
      bool copy = false;
      for (std::size_t j = 0; j < i && !copy; ++j) copy = planes[j] == planes[i];
      if (!copy && planes[i].has_on(p)) reference.on_plane[i].push_back(index);
    }
  }
  return reference;
}

double nearest_mm(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& points) {
  double best = 1e300;
  for (const Eigen::Vector3d& q : points) best = std::min(best, (p - q).norm());
  return best;
}

// Facets with fewer than three exact corners are redundant, the others bound the solid
// (or collapse, below the merge tolerance, into a tiny facet); every polygon vertex is a
// corner of its facet and every corner of a facet a vertex of its polygon, to within the
// tolerance at which compute_geometry merges corners (1e-9 of the solid's size).
void expect_same_solid(const std::vector<Facet>& facets, const Eigen::Vector3d& inside,
                       const std::string& what) {
  SCOPED_TRACE(what);
  const ReferenceSolid reference = reference_solid(facets, inside);
  const StoneGeometry g = compute_geometry(facets, what);
  Eigen::Vector3d low = reference.corners.front(), high = low;
  for (const Eigen::Vector3d& c : reference.corners) low = low.cwiseMin(c), high = high.cwiseMax(c);
  const double tolerance_mm = 1e-9 * (high - low).norm();
  int bounding = 0;
  for (std::size_t i = 0; i < facets.size(); ++i) {
    SCOPED_TRACE(facets[i].name);
    const bool redundant =
        std::count(g.redundant_facets.begin(), g.redundant_facets.end(), facets[i].name) > 0;
    EXPECT_EQ(redundant, reference.on_plane[i].size() < 3);
    if (g.facet_polygons[i].empty()) continue;
    ++bounding;
    std::vector<Eigen::Vector3d> polygon, corners;
    for (int v : g.facet_polygons[i]) polygon.push_back(g.vertices_in_stone[v]);
    for (int c : reference.on_plane[i]) corners.push_back(reference.corners[c]);
    for (const Eigen::Vector3d& p : polygon) EXPECT_LE(nearest_mm(p, corners), tolerance_mm);
    for (const Eigen::Vector3d& c : corners) EXPECT_LE(nearest_mm(c, polygon), tolerance_mm);
  }
  EXPECT_GE(bounding, 4);
  for (const Eigen::Vector3d& v : g.vertices_in_stone)
    EXPECT_LE(nearest_mm(v, reference.corners), tolerance_mm);
  for (const Eigen::Vector3d& c : reference.corners)
    EXPECT_LE(nearest_mm(c, g.vertices_in_stone), tolerance_mm);
}

Facet side_facet(const std::string& name, const Eigen::Vector3d& normal, double distance_mm) {
  return {name, "side", normal.normalized(), distance_mm};
}

std::vector<Facet> numbered_cube(double half_side_mm) {
  std::vector<Facet> f;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1})
      f.push_back(side_facet("c" + std::to_string(f.size()), sign * Eigen::Vector3d::Unit(axis),
                             half_side_mm));
  return f;
}

const Material& glass() {
  static const Material material = *named_material("crown_glass");
  return material;
}

TEST(StoneGeometryAgainstCgal, DesignedCutsWhoseCornersMeetExactly) {
  expect_same_solid(make_cut("round_brilliant", {}, glass()).facets, Eigen::Vector3d::Zero(),
                    "brilliant");
  expect_same_solid(make_cut("chaton", {}, glass()).facets, Eigen::Vector3d::Zero(), "chaton");
}

TEST(StoneGeometryAgainstCgal, CutsOffTheirDesign) {
  const std::vector<Facet> brilliant = make_cut("round_brilliant", {}, glass()).facets;
  for (unsigned seed = 1; seed <= 4; ++seed)
    expect_same_solid(test::perturbed(brilliant, 0.5, 0.02, seed), Eigen::Vector3d::Zero(),
                      "brilliant seed " + std::to_string(seed));
}

TEST(StoneGeometryAgainstCgal, RandomStones) {
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> distance(0.8, 1.2);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<Facet> f = numbered_cube(1.5);
    for (int k = 0; k < 30; ++k)
      f.push_back(side_facet("r" + std::to_string(k),
                             Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)), distance(rng)));
    expect_same_solid(f, Eigen::Vector3d::Zero(), "random " + std::to_string(trial));
  }
}

// A copy of a facet, planes touching the solid along an edge and at a corner, one missing
// it, a nearly parallel pair, and a solid that does not contain the origin.
TEST(StoneGeometryAgainstCgal, CopiesTouchingPlanesSliversAndAnOffsetSolid) {
  std::vector<Facet> f = numbered_cube(1.0);
  f.push_back(side_facet("copy_of_c0", Eigen::Vector3d::UnitX(), 1.0));
  f.push_back(side_facet("edge_touch", Eigen::Vector3d(1, 1, 0), std::sqrt(2.0)));
  f.push_back(side_facet("corner_touch", Eigen::Vector3d(1, 1, 1), std::sqrt(3.0)));
  f.push_back(side_facet("far", Eigen::Vector3d::UnitY(), 5.0));
  f.push_back(side_facet("almost_top", Eigen::Vector3d(std::sin(1e-9), 0, std::cos(1e-9)), 1.0));
  expect_same_solid(f, Eigen::Vector3d::Zero(), "cube");
  const Eigen::Vector3d offset_mm(5, -3, 2);
  for (Facet& facet_i : f) facet_i.distance_mm += facet_i.normal_in_stone.dot(offset_mm);
  expect_same_solid(f, offset_mm, "offset cube");
}

}  // namespace
}  // namespace facetlab::forward
