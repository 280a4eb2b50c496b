#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>

#include "tests/forward/cut_test_support.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::cut;
using test::expect_closed_solid;
using test::facet_named;
using test::geometry;
using test::Params;
using test::regular_polygon_area_by_apothem;

// ---------------------------------------------------------------------------------------
// The step cuts (chaton, square): volumes and areas against closed forms

// Octagonal chaton with apothem a = D/2 cos 22.5 and octagon area A(x) = 8 x^2 tan 22.5
// (regular_polygon_area_by_apothem). Cross-sections are similar octagons, so:
// - crown: frustum of height h_c = a (1 - t) tan(crown) between A(a) and A(t a):
//   V = h_c / 3 (A(a) + A(t a) + sqrt(A(a) A(t a))) = h_c / 3 A(a) (1 + t + t^2);
// - pavilion: pyramid of height h_p = a tan(pavilion), V = A(a) h_p / 3; with a culet of
//   apothem c a it is a frustum of height a (1 - c) tan(pavilion), V = h/3 A(a)(1 + c + c^2);
// - girdle: prism A(a) g.
// Areas: an inclined facet's area is its projection on z = 0 divided by cos(tilt); the crown
// facets project onto the ring A(a) - A(t a), the pavilion facets onto A(a) - A(c a); the
// girdle is 8 rectangles of width 2 a tan 22.5 and height g.
struct OctagonalExpectation {
  double volume_mm3;
  double area_mm2;
};

OctagonalExpectation chaton_closed_form(double d, double crown_deg, double pavilion_deg, double t,
                                        double g_fraction, double c) {
  const double a = d / 2 * std::cos(kPi / 8);
  const double area_a = regular_polygon_area_by_apothem(8, a);
  const double g = g_fraction * d;
  const double h_crown = a * (1 - t) * std::tan(crown_deg * kRadPerDeg);
  const double h_pavilion = a * (1 - c) * std::tan(pavilion_deg * kRadPerDeg);
  const double volume = h_crown / 3 * area_a * (1 + t + t * t) +
                        h_pavilion / 3 * area_a * (1 + c + c * c) + area_a * g;
  const double area = area_a * t * t + area_a * (1 - t * t) / std::cos(crown_deg * kRadPerDeg) +
                      area_a * (1 - c * c) / std::cos(pavilion_deg * kRadPerDeg) + area_a * c * c +
                      8 * 2 * a * std::tan(kPi / 8) * g;
  return {volume, area};
}

TEST(CutsVolume, ChatonMatchesTheOctagonalFrustumAndPyramid) {
  struct Case {
    double d, crown, pavilion, table_pct, girdle_pct, culet_pct;
  };
  for (const Case& k :
       {Case{5, 40, 43, 50, 0, 0}, Case{3, 1, 89, 0.5, 0, 0}, Case{7, 89, 1, 99.5, 0, 0},
        Case{5, 30, 45, 60, 4, 0}, Case{5, 35, 40, 40, 0, 10}, Case{2, 50, 50, 20, 10, 30}}) {
    const Stone stone = cut("chaton", {{"girdle_diameter_mm", k.d},
                                       {"crown_angle_deg", k.crown},
                                       {"pavilion_angle_deg", k.pavilion},
                                       {"table_pct", k.table_pct},
                                       {"girdle_thickness_pct", k.girdle_pct},
                                       {"culet_pct", k.culet_pct}});
    const StoneGeometry g = geometry(stone);
    const auto expected = chaton_closed_form(k.d, k.crown, k.pavilion, k.table_pct / 100,
                                             k.girdle_pct / 100, k.culet_pct / 100);
    SCOPED_TRACE(k.crown);
    EXPECT_NEAR(g.volume_mm3, expected.volume_mm3, 1e-11 * expected.volume_mm3);
    EXPECT_NEAR(g.surface_area_mm2, expected.area_mm2, 1e-11 * expected.area_mm2);
    // Girdle diameter is corner to corner: the widest vertices lie on the circle D/2.
    double widest = 0.0;
    for (const auto& v : g.vertices_in_stone) widest = std::max(widest, std::hypot(v.x(), v.y()));
    EXPECT_NEAR(widest, k.d / 2, 1e-12 * k.d);
    // Table corner to corner: its polygon's corners lie at t D / 2.
    for (int v : g.facet_polygons[stone.facet_index("table")]) {
      const auto& p = g.vertices_in_stone[v];
      EXPECT_NEAR(std::hypot(p.x(), p.y()), k.table_pct / 100 * k.d / 2, 1e-12 * k.d);
    }
  }
}

// Square cut, side s: crown frustum between squares s and t s of height
// h_c = s/2 (1 - t) tan(crown): V = h_c / 3 s^2 (1 + t + t^2); pavilion pyramid of height
// s/2 tan(pavilion) (frustum with culet side c s: height s/2 (1 - c) tan, factor 1 + c + c^2);
// girdle box s^2 g. Areas by projection as for the chaton; girdle 4 s g.
TEST(CutsVolume, SquareMatchesFrustumPlusPyramid) {
  struct Case {
    double s, crown, pavilion, table_pct, girdle_pct, culet_pct;
  };
  for (const Case& k :
       {Case{5, 42, 42, 46, 0, 0}, Case{4, 1, 89, 0.5, 0, 0}, Case{4, 89, 1, 99.5, 0, 0},
        Case{3, 30, 45, 60, 8, 0}, Case{6, 35, 40, 40, 5, 20}}) {
    const StoneGeometry g = geometry(cut("square", {{"side_mm", k.s},
                                                    {"crown_angle_deg", k.crown},
                                                    {"pavilion_angle_deg", k.pavilion},
                                                    {"table_pct", k.table_pct},
                                                    {"girdle_thickness_pct", k.girdle_pct},
                                                    {"culet_pct", k.culet_pct}}));
    const double t = k.table_pct / 100, c = k.culet_pct / 100, gird = k.girdle_pct / 100 * k.s;
    const double base = k.s * k.s;
    const double h_crown = k.s / 2 * (1 - t) * std::tan(k.crown * kRadPerDeg);
    const double h_pavilion = k.s / 2 * (1 - c) * std::tan(k.pavilion * kRadPerDeg);
    const double volume = h_crown / 3 * base * (1 + t + t * t) +
                          h_pavilion / 3 * base * (1 + c + c * c) + base * gird;
    const double area = base * t * t + base * (1 - t * t) / std::cos(k.crown * kRadPerDeg) +
                        base * (1 - c * c) / std::cos(k.pavilion * kRadPerDeg) + base * c * c +
                        4 * k.s * gird;
    SCOPED_TRACE(k.crown);
    EXPECT_NEAR(g.volume_mm3, volume, 1e-11 * volume);
    EXPECT_NEAR(g.surface_area_mm2, area, 1e-11 * area);
  }
}

// The square of thesis ch. 9.4.2: opposite upper facets, and opposite lower facets, meet at
// 96 deg (the apex angle of the cross-section), the table side is 0.46 of the stone side.
TEST(CutsVolume, SquareDefaultsAreTheThesisSquare) {
  const Stone stone = cut("square");
  for (const char* tier : {"crown", "pavilion"}) {
    const Eigen::Vector3d a = facet_named(stone, std::string(tier) + "_1").normal_in_stone;
    const Eigen::Vector3d b = facet_named(stone, std::string(tier) + "_3").normal_in_stone;
    // Angle inside the wedge of two planes = 180 deg - angle between their outward normals.
    EXPECT_NEAR(180.0 - std::acos(a.dot(b)) / kRadPerDeg, 96.0, 1e-12) << tier;
  }
  const StoneGeometry g = geometry(stone);
  double table_half_side = 0.0;
  for (int v : g.facet_polygons[stone.facet_index("table")]) {
    table_half_side = std::max(table_half_side, std::abs(g.vertices_in_stone[v].x()));
  }
  EXPECT_NEAR(2 * table_half_side / 5.0, 0.46, 1e-12);
}

// The step cut beyond its two configurations: any symmetry, sized either way, is a closed
// solid with a table, n crown, n pavilion (and n girdle, a culet) facets; sized corner to
// corner its girdle corners lie on the circle of the size, flat to flat its sides at half
// the size from the axis.
TEST(CutsStep, AnySymmetryIsAClosedStepCut) {
  for (int sides : {3, 5, 6, 12}) {
    for (bool corner_to_corner : {false, true}) {
      StepCutParameters<double> p;
      p.outline = {sides, corner_to_corner};
      p.size_mm = 4.0;
      p.crown_angle_rad = 35.0 * kRadPerDeg;
      p.pavilion_angle_rad = 42.0 * kRadPerDeg;
      p.table_fraction = 0.5;
      p.girdle_thickness_fraction = 0.03;
      p.culet_fraction = 0.1;
      p.with_girdle = p.with_culet = true;
      Stone stone;
      stone.name = "step " + std::to_string(sides) + (corner_to_corner ? " corners" : " flats");
      stone.facets = step_cut_facets(p);
      expect_closed_solid(stone, 3 * sides + 2, stone.name);
      const StoneGeometry g = geometry(stone);
      double widest = 0.0;
      for (const auto& v : g.vertices_in_stone) widest = std::max(widest, std::hypot(v.x(), v.y()));
      const double corner_radius = corner_to_corner ? 2.0 : 2.0 / std::cos(kPi / sides);
      EXPECT_NEAR(widest, corner_radius, 1e-12) << stone.name;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Euler characteristic and non-redundancy over parameter sweeps

TEST(CutsEuler, ChatonAndSquareSweeps) {
  int solids = 0;
  for (const char* type : {"chaton", "square"}) {
    const std::string size = std::string(type) == "chaton" ? "girdle_diameter_mm" : "side_mm";
    for (double crown : {1.0, 30.0, 89.0})
      for (double pavilion : {1.0, 45.0, 89.0})
        for (double table : {0.1, 50.0, 99.9})
          for (int variant = 0; variant < 4; ++variant) {
            const Params p = {{size, 4.0},
                              {"crown_angle_deg", crown},
                              {"pavilion_angle_deg", pavilion},
                              {"table_pct", table},
                              {"girdle_thickness_pct", variant & 1 ? 3.0 : 0.0},
                              {"culet_pct", variant & 2 ? 10.0 : 0.0}};
            const int sides = std::string(type) == "chaton" ? 8 : 4;
            const size_t count = 1 + 2 * sides + (variant & 1 ? sides : 0) + (variant & 2 ? 1 : 0);
            expect_closed_solid(cut(type, p), count,
                                std::string(type) + " " + std::to_string(crown) + " " +
                                    std::to_string(pavilion) + " " + std::to_string(table) + " v" +
                                    std::to_string(variant));
            ++solids;
          }
  }
  EXPECT_EQ(solids, 216);
}

}  // namespace
}  // namespace facetlab::forward
