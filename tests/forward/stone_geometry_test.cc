#include "forward/stone_geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "forward/cuts.h"
#include "forward/material.h"
#include "tests/forward/test_stones.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

using test::cube;
using test::octahedron;

Facet facet(const std::string& name, Eigen::Vector3d normal, double distance_mm) {
  return {name, "side", normal.normalized(), distance_mm};
}

TEST(StoneGeometry, CubeCountsVolumeArea) {
  const auto g = compute_geometry(cube(1.0), "cube");
  EXPECT_EQ(g.vertices_in_stone.size(), 8u);
  EXPECT_EQ(g.edges.size(), 12u);
  EXPECT_EQ(g.euler_characteristic(), 2);
  EXPECT_NEAR(g.volume_mm3, 8.0, 1e-12);         // (2 * 1 mm)^3
  EXPECT_NEAR(g.surface_area_mm2, 24.0, 1e-12);  // 6 * (2 mm)^2
  EXPECT_TRUE(g.redundant_facets.empty());
  for (const auto& e : g.edges) {
    EXPECT_GE(e.facet_left, 0);
    EXPECT_GE(e.facet_right, 0);
    EXPECT_NE(e.facet_left, e.facet_right);
  }
}

TEST(StoneGeometry, PolygonsAreCounterClockwiseSeenFromOutside) {
  const auto facets = octahedron(2.0);
  const auto g = compute_geometry(facets, "octahedron");
  for (size_t i = 0; i < facets.size(); ++i) {
    const auto& p = g.facet_polygons[i];
    ASSERT_EQ(p.size(), 3u);
    const Eigen::Vector3d normal =
        (g.vertices_in_stone[p[1]] - g.vertices_in_stone[p[0]])
            .cross(g.vertices_in_stone[p[2]] - g.vertices_in_stone[p[0]]);
    EXPECT_GT(normal.dot(facets[i].normal_in_stone), 0.0);
  }
}

TEST(StoneGeometry, OctahedronClosedForms) {
  const double a = 2.0;
  const auto g = compute_geometry(octahedron(a), "octahedron");
  EXPECT_EQ(g.vertices_in_stone.size(), 6u);
  EXPECT_EQ(g.edges.size(), 12u);
  // Volume of |x|+|y|+|z| <= a is 4/3 a^3; each face is equilateral with side a sqrt2.
  EXPECT_NEAR(g.volume_mm3, 4.0 / 3.0 * a * a * a, 1e-12);
  EXPECT_NEAR(g.surface_area_mm2, 8.0 * std::sqrt(3.0) / 4.0 * 2.0 * a * a, 1e-12);
}

// Many facets through one point (a culet) must give one vertex, not a cluster.
TEST(StoneGeometry, ManyPlanesThroughOnePointGiveOneVertex) {
  std::vector<Facet> f;
  const double angle = 40.0 * M_PI / 180.0;
  for (int k = 0; k < 16; ++k) {
    const double phi = k * M_PI / 8.0;
    // Plane through the apex (0,0,-2): n . x = n . apex.
    const Eigen::Vector3d n(std::sin(angle) * std::cos(phi), std::sin(angle) * std::sin(phi),
                            -std::cos(angle));
    f.push_back({"p" + std::to_string(k), "pavilion", n, n.dot(Eigen::Vector3d(0, 0, -2))});
  }
  f.push_back({"table", "table", Eigen::Vector3d::UnitZ(), 0.5});
  const auto g = compute_geometry(f, "pyramid");
  EXPECT_EQ(g.vertices_in_stone.size(), 17u);  // 16 table corners + the apex
  EXPECT_EQ(g.euler_characteristic(), 2);
  int apex_count = 0;
  for (const auto& v : g.vertices_in_stone)
    apex_count += (v - Eigen::Vector3d(0, 0, -2)).norm() < 1e-9;
  EXPECT_EQ(apex_count, 1);
}

// Planes meant to meet in one corner but off by rounding (1e-15 mm) leave a cluster of
// exact vertices; they are merged into one and the topology stays that of the design.
TEST(StoneGeometry, NearlyConcurrentPlanesMergeIntoOneCorner) {
  std::vector<Facet> f;
  const double angle = 41.0 * M_PI / 180.0;
  for (int k = 0; k < 8; ++k) {
    const double phi = k * M_PI / 4.0 + 0.1;
    const Eigen::Vector3d n(std::sin(angle) * std::cos(phi), std::sin(angle) * std::sin(phi),
                            -std::cos(angle));
    const double wobble_mm = (k % 3 - 1) * 1e-15;
    f.push_back(
        {"p" + std::to_string(k), "pavilion", n, n.dot(Eigen::Vector3d(0, 0, -2)) + wobble_mm});
  }
  f.push_back({"table", "table", Eigen::Vector3d::UnitZ(), 0.5});
  const auto g = compute_geometry(f, "pyramid");
  EXPECT_EQ(g.vertices_in_stone.size(), 9u);  // 8 table corners + one apex
  EXPECT_EQ(g.edges.size(), 16u);
  EXPECT_EQ(g.euler_characteristic(), 2);
  EXPECT_TRUE(g.tiny_facets.empty());
}

TEST(StoneGeometry, ReportsRedundantFacetsByName) {
  auto f = cube(1.0);
  f.push_back(facet("far", Eigen::Vector3d::UnitX(), 5.0));                    // misses the solid
  f.push_back(facet("edge_touch", Eigen::Vector3d(1, 1, 0), std::sqrt(2.0)));  // touches an edge
  // A plane through a corner: its rounded coefficients either miss the corner or chip it.
  f.push_back(facet("vertex_touch", Eigen::Vector3d(1, 1, 1), std::sqrt(3.0)));
  const auto g = compute_geometry(f, "cube");
  ASSERT_GE(g.redundant_facets.size(), 2u);
  EXPECT_EQ(g.redundant_facets[0], "far");
  EXPECT_EQ(g.redundant_facets[1], "edge_touch");
  const bool corner_reported =
      g.redundant_facets.size() == 3 || g.tiny_facets == std::vector<std::string>{"vertex_touch"};
  EXPECT_TRUE(corner_reported);
  EXPECT_EQ(g.euler_characteristic(), 2);
  EXPECT_NEAR(g.volume_mm3, 8.0, 1e-12);
}

TEST(StoneGeometry, ReportsTinyFacets) {
  auto f = cube(1.0);
  // Cut the corner (1,1,1) by 1e-6 mm along the diagonal: an equilateral triangle of side
  // sqrt(6) * 1e-6 mm, area ~ 2.6e-12 mm^2, far below 1e-9 of the 24 mm^2 surface.
  f.push_back(facet("chip", Eigen::Vector3d(1, 1, 1), std::sqrt(3.0) - 1e-6));
  const auto g = compute_geometry(f, "cube");
  EXPECT_EQ(g.tiny_facets, std::vector<std::string>{"chip"});
  EXPECT_EQ(g.euler_characteristic(), 2);
  EXPECT_NEAR(g.facet_area_mm2.back(), std::sqrt(3.0) / 4.0 * 6e-12, 1e-15);
}

TEST(StoneGeometry, NearlyParallelFacetsStayConsistent) {
  auto f = cube(1.0);
  // A second top plane tilted by 1e-9 rad: it cuts a sliver wedge off the top face.
  f.push_back(facet("almost_top", Eigen::Vector3d(std::sin(1e-9), 0, std::cos(1e-9)), 1.0));
  const auto g = compute_geometry(f, "cube");
  EXPECT_EQ(g.euler_characteristic(), 2);
  EXPECT_NEAR(g.volume_mm3, 8.0, 1e-8);
}

TEST(StoneGeometry, RejectsOpenEmptyAndBadFacetSets) {
  auto open = cube(1.0);
  open.pop_back();  // no -z facet: unbounded downward
  EXPECT_THROW(compute_geometry(open, "open.json"), InputError);
  auto few = cube(1.0);
  few.resize(3);
  EXPECT_THROW(compute_geometry(few, "few"), InputError);
  auto empty = cube(1.0);
  empty.push_back(facet("beyond", -Eigen::Vector3d::UnitX(), -2.0));  // x >= 2 and x <= 1
  EXPECT_THROW(compute_geometry(empty, "empty.json"), InputError);
  auto flat = cube(1.0);
  flat[0].distance_mm = -1.0;  // x <= -1 and x >= -1: zero volume
  EXPECT_THROW(compute_geometry(flat, "flat.json"), InputError);
  auto nan = cube(1.0);
  nan[2].normal_in_stone.x() = std::nan("");
  EXPECT_THROW(compute_geometry(nan, "nan.json"), InputError);
  auto prism_without_caps = cube(1.0);
  prism_without_caps.resize(4);
  try {
    compute_geometry(prism_without_caps, "stone.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stone.json"), std::string::npos);
  }
}

TEST(StoneGeometry, OriginOutsideTheSolidIsFine) {
  auto f = cube(1.0);
  for (auto& facet_i : f)
    facet_i.distance_mm += facet_i.normal_in_stone.dot(Eigen::Vector3d(5, 0, 0));
  const auto g = compute_geometry(f, "shifted");
  EXPECT_NEAR(g.volume_mm3, 8.0, 1e-12);
}

// Random convex stones: Euler's formula, and the volume against an independent count of
// grid points inside all half-spaces.
TEST(StoneGeometry, RandomStonesEulerAndVolume) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> distance(0.8, 1.2);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Facet> f = cube(1.5);  // keeps every random stone bounded
    for (int k = 0; k < 30; ++k) {
      f.push_back(facet("r" + std::to_string(k),
                        Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)), distance(rng)));
    }
    const auto g = compute_geometry(f, "random");
    EXPECT_EQ(g.euler_characteristic(), 2);
    const int n = 80;
    const double h = 3.0 / n;
    long inside = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const Eigen::Vector3d p(-1.5 + (i + 0.5) * h, -1.5 + (j + 0.5) * h, -1.5 + (k + 0.5) * h);
          bool in = true;
          for (const auto& facet_i : f)
            in = in && facet_i.normal_in_stone.dot(p) <= facet_i.distance_mm;
          inside += in;
        }
    // Midpoint counting errs by about surface * h / 2 at worst; typically far less.
    EXPECT_NEAR(g.volume_mm3, inside * h * h * h, 0.5 * g.surface_area_mm2 * h * 0.2);
  }
}

}  // namespace
}  // namespace facetlab::forward

namespace facetlab::forward {
namespace {

// The same facets give the same solid bit for bit, whatever the heap looks like: CGAL's
// dual hull lists its faces in an order that follows the heap, and nothing of the solid
// may follow that order.
// - A brilliant's girdle and table corners are clusters of vertices 1e-16 mm apart that
//   are merged into one; when the merged vertex was the cluster's first in the hull's
//   order, the same stone traced twice in one process differed at 1e-13 px, and equal-flux
//   traces swapped places (a brilliant fit then landed 0.47 or 0.65 deg off depending on
//   what had run before it).
// - A corner's rounding to double depended on whether CGAL had computed its exact value
//   already, for a comparison in that order, and on which triple of the planes meeting in
//   it the hull took: the brilliant a hair off its design (the 1e-7 seeds) came out with
//   corners an ulp apart after some of these allocation patterns, and a cut-model fit
//   differed in its sixth digit with what the process had allocated before.
TEST(StoneGeometry, SameFacetsSameSolidWhateverTheHeap) {
  const Material glass = *named_material("crown_glass");
  const std::vector<Facet> brilliant = make_cut("round_brilliant", {}, glass).facets;
  std::vector<std::pair<std::string, std::vector<Facet>>> stones = {
      {"brilliant", make_cut("round_brilliant", {{"girdle_thickness_pct", 2.0}}, glass).facets},
      {"chaton", make_cut("chaton", {}, glass).facets}};
  for (unsigned seed = 1; seed <= 6; ++seed)
    stones.push_back({"brilliant seed " + std::to_string(seed),
                      test::perturbed(brilliant, seed <= 3 ? 0.5 : 1e-7, 1e-7, seed)});
  for (const auto& [what, facets] : stones) {
    SCOPED_TRACE(what);
    const StoneGeometry first = compute_geometry(facets, what);
    std::vector<std::vector<double>> clutter;
    for (int round = 0; round < 12; ++round) {
      // Blocks of assorted sizes, every third freed again, before the solid is recomputed.
      for (int k = 0; k < 250 * (round + 1); ++k)
        clutter.emplace_back(1 + (k * 37 + round * 11) % 300, 1.0);
      for (std::size_t k = round; k < clutter.size(); k += 3) clutter[k] = {};
      const StoneGeometry again = compute_geometry(facets, what);
      ASSERT_EQ(again.vertices_in_stone.size(), first.vertices_in_stone.size());
      for (std::size_t v = 0; v < first.vertices_in_stone.size(); ++v)  // bit for bit
        ASSERT_EQ(again.vertices_in_stone[v], first.vertices_in_stone[v]) << "round " << round;
      ASSERT_EQ(again.facet_polygons, first.facet_polygons) << "round " << round;
    }
  }
}

}  // namespace
}  // namespace facetlab::forward
