#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tests/forward/cut_test_support.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::clustered;
using test::cut;
using test::error_of;
using test::expect_closed_solid;
using test::geometry;
using test::Params;
using test::regular_polygon_area_by_apothem;

// ---------------------------------------------------------------------------------------
// The round brilliant, rebuilt independently from its defining points

// The defining points of a brilliant without girdle facets, computed here from the GIA
// definitions by plane equations (not by the library's closed forms): G_k, H_k on the girdle
// circle; bezel k through G_k tilted by the crown angle; the table corner T_k on bezel k at
// radius t R; the star tip S_k at azimuth psi_k on bezel k, its radius set by the star length
// measured from the table edge's midpoint; L_k on pavilion main k at radius (1 - lower) R;
// the culet point where the mains cross the axis.
struct BrilliantDesign {
  std::array<Eigen::Vector3d, 8> t, s, g, h, l;
  Eigen::Vector3d culet;
};

BrilliantDesign brilliant_design(double d, double crown_deg, double pavilion_deg, double table,
                                 double star, double lower) {
  const double r = d / 2;
  BrilliantDesign design;
  const auto horizontal = [](double azimuth, double radius) {
    return Eigen::Vector3d(radius * std::cos(azimuth), radius * std::sin(azimuth), 0.0);
  };
  // z on the plane n . x = n . p0 above the horizontal point q.
  const auto lift = [](const Eigen::Vector3d& n, const Eigen::Vector3d& p0, Eigen::Vector3d q) {
    q.z() = (n.dot(p0) - n.x() * q.x() - n.y() * q.y()) / n.z();
    return q;
  };
  const double a = crown_deg * kRadPerDeg, b = pavilion_deg * kRadPerDeg;
  for (int k = 0; k < 8; ++k) {
    const double phi = k * kPi / 4, psi = phi + kPi / 8;
    design.g[k] = horizontal(phi, r);
    design.h[k] = horizontal(psi, r);
    const Eigen::Vector3d bezel(std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi),
                                std::cos(a));
    const Eigen::Vector3d main(std::sin(b) * std::cos(phi), std::sin(b) * std::sin(phi),
                               -std::cos(b));
    design.t[k] = lift(bezel, design.g[k], horizontal(phi, table * r));
    const double next_phi = (k + 1) * kPi / 4;
    const double edge_mid =
        (horizontal(phi, table * r) + horizontal(next_phi, table * r)).norm() / 2;
    design.s[k] = lift(bezel, design.g[k], horizontal(psi, edge_mid + star * (r - edge_mid)));
    design.l[k] = lift(main, design.g[k], horizontal(psi, (1 - lower) * r));
    design.culet = lift(main, design.g[k], Eigen::Vector3d::Zero());
  }
  return design;
}

// The 57 facet outlines of the design, each in cyclic order.
std::vector<std::vector<Eigen::Vector3d>> brilliant_polygons(const BrilliantDesign& x) {
  std::vector<std::vector<Eigen::Vector3d>> polygons;
  polygons.push_back({x.t.begin(), x.t.end()});
  for (int k = 0; k < 8; ++k) {
    const int prev = (k + 7) % 8, next = (k + 1) % 8;
    polygons.push_back({x.t[k], x.s[k], x.g[k], x.s[prev]});   // bezel kite
    polygons.push_back({x.t[k], x.s[k], x.t[next]});           // star
    polygons.push_back({x.g[k], x.h[k], x.s[k]});              // upper girdle
    polygons.push_back({x.h[k], x.g[next], x.s[k]});           // upper girdle
    polygons.push_back({x.g[k], x.l[k], x.culet, x.l[prev]});  // pavilion main kite
    polygons.push_back({x.g[k], x.l[k], x.h[k]});              // lower girdle
    polygons.push_back({x.h[k], x.l[k], x.g[next]});           // lower girdle
  }
  return polygons;
}

// Divergence theorem about an interior point o: V = sum over facets of area * (distance of
// the facet's plane from o) / 3, with area and plane taken from the polygon's own corners.
// Also reports the largest distance of a corner from its polygon's plane (flatness).
double volume_from_polygons(const std::vector<std::vector<Eigen::Vector3d>>& polygons,
                            const Eigen::Vector3d& o, double* worst_flatness_mm) {
  double volume = 0.0;
  *worst_flatness_mm = 0.0;
  for (const auto& poly : polygons) {
    Eigen::Vector3d twice_area = Eigen::Vector3d::Zero();
    for (size_t i = 1; i + 1 < poly.size(); ++i) {
      twice_area += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    const Eigen::Vector3d n = twice_area.normalized();
    for (const auto& p : poly) {
      *worst_flatness_mm = std::max(*worst_flatness_mm, std::abs(n.dot(p - poly[0])));
    }
    volume += 0.5 * twice_area.norm() * std::abs(n.dot(poly[0] - o)) / 3.0;
  }
  return volume;
}

TEST(CutsBrilliant, SolidIsTheDesignedBrilliant) {
  struct Case {
    double d, crown, pavilion, table_pct, star_pct, lower_pct;
  };
  for (const Case& k : {Case{5, 34.5, 40.75, 57, 50, 77}, Case{6.5, 1, 89, 5, 60, 10},
                        Case{4, 89, 1, 90, 99.5, 99}, Case{5, 25, 42, 70, 80, 50}}) {
    SCOPED_TRACE(k.crown);
    const Stone stone = cut("round_brilliant", {{"girdle_diameter_mm", k.d},
                                                {"crown_angle_deg", k.crown},
                                                {"pavilion_angle_deg", k.pavilion},
                                                {"table_pct", k.table_pct},
                                                {"star_length_pct", k.star_pct},
                                                {"lower_girdle_pct", k.lower_pct}});
    const StoneGeometry g = geometry(stone);
    EXPECT_TRUE(g.redundant_facets.empty());
    const BrilliantDesign design = brilliant_design(k.d, k.crown, k.pavilion, k.table_pct / 100,
                                                    k.star_pct / 100, k.lower_pct / 100);
    // 8 T + 8 S + 8 G + 8 H + 8 L + culet = 41 corners; each CGAL vertex is one of them.
    std::vector<Eigen::Vector3d> corners;
    for (const auto* set : {&design.t, &design.s, &design.g, &design.h, &design.l}) {
      corners.insert(corners.end(), set->begin(), set->end());
    }
    corners.push_back(design.culet);
    const double tolerance = 1e-9 * k.d * (1 + std::tan(k.pavilion * kRadPerDeg));
    EXPECT_EQ(clustered(g.vertices_in_stone, tolerance).size(), 41u);
    for (const auto& v : g.vertices_in_stone) {
      const bool designed = std::any_of(corners.begin(), corners.end(),
                                        [&](const auto& c) { return (v - c).norm() < tolerance; });
      EXPECT_TRUE(designed) << v.transpose();
    }
    // Volume: divergence theorem over the designed outlines vs CGAL's volume.
    double flatness = 0.0;
    const Eigen::Vector3d inside(0, 0, 0.5 * (design.t[0].z() + design.culet.z()));
    const double volume = volume_from_polygons(brilliant_polygons(design), inside, &flatness);
    EXPECT_LT(flatness, tolerance);  // the four corners of every kite are coplanar
    EXPECT_NEAR(g.volume_mm3, volume, 1e-10 * volume);
  }
}

// Monte-Carlo: the fraction of uniform points in the bounding box that satisfy every facet
// inequality estimates volume / box volume with standard error sqrt(p (1 - p) / N).
TEST(CutsBrilliant, MonteCarloVolumeAgrees) {
  const Stone stone = cut("round_brilliant");
  const StoneGeometry g = geometry(stone);
  Eigen::Vector3d lo = g.vertices_in_stone[0], hi = lo;
  for (const auto& v : g.vertices_in_stone) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  std::mt19937_64 random(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int samples = 200000;
  int inside = 0;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector3d p =
        lo + (hi - lo).cwiseProduct(Eigen::Vector3d(unit(random), unit(random), unit(random)));
    inside += std::all_of(stone.facets.begin(), stone.facets.end(), [&](const Facet& f) {
      return f.normal_in_stone.dot(p) <= f.distance_mm;
    });
  }
  const double box = (hi - lo).prod();
  const double fraction = double(inside) / samples;
  const double sigma = box * std::sqrt(fraction * (1 - fraction) / samples);
  EXPECT_NEAR(g.volume_mm3, fraction * box, 4 * sigma);
}

// Measured back from the solid, the proportions are the parameters (GIA definitions):
// crown height = (1 - t)/2 tan(crown) D, pavilion depth = tan(pavilion) D / 2, the star tip and
// lower girdle tip radii from the star and lower half lengths.
TEST(CutsBrilliant, ProportionsMeasuredFromTheSolid) {
  const double d = 5.0, t = 0.57, s = 0.5, l = 0.77;
  const Stone stone = cut("round_brilliant");
  const StoneGeometry g = geometry(stone);
  const auto vertices_of = [&](const std::string& name) {
    std::vector<Eigen::Vector3d> out;
    for (int v : g.facet_polygons[stone.facet_index(name)]) out.push_back(g.vertices_in_stone[v]);
    return out;
  };
  const auto radius = [](const Eigen::Vector3d& v) { return std::hypot(v.x(), v.y()); };
  double top = -1e9, bottom = 1e9, widest = 0.0;
  for (const auto& v : g.vertices_in_stone) {
    top = std::max(top, v.z());
    bottom = std::min(bottom, v.z());
    widest = std::max(widest, radius(v));
  }
  EXPECT_NEAR(top, (1 - t) / 2 * std::tan(34.5 * kRadPerDeg) * d, 1e-12);
  EXPECT_NEAR(bottom, -std::tan(40.75 * kRadPerDeg) * d / 2, 1e-12);
  EXPECT_NEAR(widest, d / 2, 1e-12);
  for (const auto& v : vertices_of("table")) EXPECT_NEAR(radius(v), t * d / 2, 1e-12);
  // Star 1: its outermost corner is the tip; the table edge midpoint is at t R cos 22.5.
  double tip = 0.0;
  for (const auto& v : vertices_of("star_1")) tip = std::max(tip, radius(v));
  const double edge = t * d / 2 * std::cos(kPi / 8);
  EXPECT_NEAR((tip - edge) / (d / 2 - edge), s, 1e-12);
  // Lower girdle 1: its innermost corner is the tip L_0.
  double lower_tip = 1e9;
  for (const auto& v : vertices_of("lower_girdle_1")) lower_tip = std::min(lower_tip, radius(v));
  EXPECT_NEAR((d / 2 - lower_tip) / (d / 2), l, 1e-12);
  // Facet shapes: stars and girdle halves are triangles, bezels and mains kites, table octagon.
  EXPECT_EQ(clustered(vertices_of("table"), 1e-9).size(), 8u);
  for (int k = 1; k <= 8; ++k) {
    EXPECT_EQ(clustered(vertices_of("bezel_" + std::to_string(k)), 1e-9).size(), 4u);
    EXPECT_EQ(clustered(vertices_of("star_" + std::to_string(k)), 1e-9).size(), 3u);
    EXPECT_EQ(clustered(vertices_of("pavilion_" + std::to_string(k)), 1e-9).size(), 4u);
  }
  for (int k = 1; k <= 16; ++k) {
    EXPECT_EQ(clustered(vertices_of("upper_girdle_" + std::to_string(k)), 1e-9).size(), 3u);
    EXPECT_EQ(clustered(vertices_of("lower_girdle_" + std::to_string(k)), 1e-9).size(), 3u);
  }
}

// With girdle facets the crown and pavilion move apart by g and the girdle band is a
// 16-gon prism of circumradius R and height g: the volume grows by exactly the band,
// 16/2 R^2 sin(22.5 deg) g. A culet of corner-to-corner width c D removes the octagonal
// pyramid below it: apothem c R cos 22.5, height c R cos 22.5 tan(pavilion), volume
// A(apothem) height / 3.
TEST(CutsBrilliant, GirdleBandAndCuletChangeTheVolumeByClosedForms) {
  const double d = 5.0, r = d / 2;
  const double base = geometry(cut("round_brilliant")).volume_mm3;
  const double g = 0.03 * d;
  const double with_girdle =
      geometry(cut("round_brilliant", {{"girdle_thickness_pct", 3.0}})).volume_mm3;
  EXPECT_NEAR(with_girdle - base, 8 * r * r * std::sin(kPi / 8) * g, 1e-11);
  const double c = 0.04;
  const double with_culet = geometry(cut("round_brilliant", {{"culet_pct", 4.0}})).volume_mm3;
  const double apothem = c * r * std::cos(kPi / 8);
  const double removed =
      regular_polygon_area_by_apothem(8, apothem) * apothem * std::tan(40.75 * kRadPerDeg) / 3;
  EXPECT_NEAR(base - with_culet, removed, 1e-11);
}

// 32 girdle facets: the band's top outline dips below g/2 between the 16 points; every
// facet still bounds, and the outline at z = 0 is the regular 32-gon inscribed in D.
TEST(CutsBrilliant, ThirtyTwoGirdleFacets) {
  const Stone stone =
      cut("round_brilliant", {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}});
  const StoneGeometry g = geometry(stone);
  EXPECT_TRUE(g.redundant_facets.empty());
  for (int j = 1; j <= 32; ++j) {
    const int index = stone.facet_index("girdle_" + std::to_string(j));
    ASSERT_GE(index, 0);
    // A vertical facet between two 32-gon corners: 4 corners (two up, two down).
    std::vector<Eigen::Vector3d> corners;
    for (int v : g.facet_polygons[index]) corners.push_back(g.vertices_in_stone[v]);
    EXPECT_EQ(clustered(corners, 1e-9).size(), 4u);
    for (int v : g.facet_polygons[index]) {
      EXPECT_NEAR(std::hypot(g.vertices_in_stone[v].x(), g.vertices_in_stone[v].y()), 2.5, 1e-12);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Euler characteristic and non-redundancy over parameter sweeps

// Release only: 27 s under the sanitizers, where BrilliantExtremes and the CutsBrilliant
// tests build the same brilliant's solid.
TEST(CutsEulerReleaseOnly, BrilliantSweep) {
  const double cos_sector = std::cos(kPi / 8);
  int variant = 0;
  for (double crown : {1.0, 34.5, 89.0})
    for (double pavilion : {1.0, 40.75, 89.0})
      for (double table : {5.0, 57.0, 85.0})
        for (double star_step : {0.05, 0.95})
          for (double lower : {5.0, 95.0}) {
            // The shortest star whose tip lies below the table corners (see the header):
            // r_S cos 22.5 > r_T, solved for the star length.
            const double t = table / 100;
            const double star_min =
                100 * t * (1 - cos_sector * cos_sector) / (cos_sector * (1 - t * cos_sector));
            const double star = star_min + star_step * (100 - star_min);
            const int kind = variant++ % 4;  // none, culet, girdle 16, girdle 16 + culet
            const bool with_culet = kind & 1, with_girdle = kind & 2;
            const Params p = {{"crown_angle_deg", crown},
                              {"pavilion_angle_deg", pavilion},
                              {"table_pct", table},
                              {"star_length_pct", star},
                              {"lower_girdle_pct", lower},
                              {"girdle_thickness_pct", with_girdle ? 2.0 : 0.0},
                              {"culet_pct", with_culet ? 0.5 * (100 - lower) : 0.0}};
            expect_closed_solid(
                cut("round_brilliant", p), 57 + (with_culet ? 1 : 0) + (with_girdle ? 16 : 0),
                "crown " + std::to_string(crown) + " pavilion " + std::to_string(pavilion) +
                    " table " + std::to_string(table) + " star " + std::to_string(star) +
                    " lower " + std::to_string(lower) + " kind " + std::to_string(kind));
          }
  EXPECT_EQ(variant, 108);
}

// The brilliant's extremes: a table of 0.1 % (the stars nearly meet at the centre) and the
// widest table that still fits stars (below cos 22.5 = 92.39 %, with 99.5 % stars); the
// shortest star just above its limit for table 57 % (19.0863, see CutsErrors).
TEST(CutsEuler, BrilliantExtremes) {
  expect_closed_solid(cut("round_brilliant", {{"table_pct", 0.1}, {"star_length_pct", 1.0}}), 57,
                      "table 0.1");
  expect_closed_solid(cut("round_brilliant", {{"table_pct", 92.0}, {"star_length_pct", 99.5}}), 57,
                      "table 92");
  expect_closed_solid(cut("round_brilliant", {{"star_length_pct", 19.2}}), 57, "star 19.2");
  expect_closed_solid(cut("round_brilliant", {{"crown_angle_deg", 89.0},
                                              {"pavilion_angle_deg", 89.0},
                                              {"girdle_thickness_pct", 100.0},
                                              {"culet_pct", 22.9}}),
                      74, "steep, thick girdle, widest culet");
}

// ---------------------------------------------------------------------------------------
// Relations between parameters

TEST(CutsErrors, BrilliantRelationsAreChecked) {
  // Shortest star for table 57: 100 t (1 - c^2) / (c (1 - t c)), c = cos 22.5 -> 19.0863.
  EXPECT_EQ(error_of("round_brilliant", {{"star_length_pct", 19.0}}),
            "cut round_brilliant: parameter 'star_length_pct' = 19: must exceed 19.08626611 for "
            "table_pct = 57 (the star tips must lie below the table corners)");
  EXPECT_NO_THROW(cut("round_brilliant", {{"star_length_pct", 19.2}}));
  // No star fits a table wider than cos 22.5 = 92.39 %.
  EXPECT_NE(error_of("round_brilliant", {{"table_pct", 93.0}, {"star_length_pct", 99.0}})
                .find("no star length fits table_pct = 93"),
            std::string::npos);
  EXPECT_NO_THROW(cut("round_brilliant", {{"table_pct", 92.0}, {"star_length_pct", 99.0}}));
  EXPECT_EQ(error_of("round_brilliant", {{"culet_pct", 23.0}}),
            "cut round_brilliant: parameter 'culet_pct' = 23: must be below 100 - "
            "lower_girdle_pct = 23 (the culet must stay above the lower girdle tips)");
  EXPECT_EQ(error_of("round_brilliant", {{"girdle_facets", 24.0}}),
            "cut round_brilliant: parameter 'girdle_facets' = 24: must be 16 or 32");
  const std::string thin =
      error_of("round_brilliant", {{"girdle_thickness_pct", 1.0}, {"girdle_facets", 32.0}});
  EXPECT_NE(thin.find("parameter 'girdle_thickness_pct' = 1: must exceed 1.7"), std::string::npos)
      << thin;
}

// Just above the 32-facet girdle limit the solid is still whole; the limit is the dip of the
// upper plus lower girdle facets at the added corners (derived in round_brilliant.cc), so the
// band between them is nearly pinched: its thinnest height tends to zero.
TEST(CutsErrors, ThirtyTwoFacetGirdleLimitIsWhereTheBandPinches) {
  const std::string message =
      error_of("round_brilliant", {{"girdle_thickness_pct", 0.5}, {"girdle_facets", 32.0}});
  const size_t at = message.find("must exceed ");
  ASSERT_NE(at, std::string::npos) << message;
  const double limit_pct = std::stod(message.substr(at + 12));
  const double d = 5.0;
  const Stone stone = cut("round_brilliant",
                          {{"girdle_thickness_pct", limit_pct * 1.001}, {"girdle_facets", 32.0}});
  const StoneGeometry g = geometry(stone);
  EXPECT_TRUE(g.redundant_facets.empty());
  // girdle_1 spans azimuths 0..11.25 deg; its corner at 11.25 deg is the thinnest point.
  double thinnest = 1e9;
  const int index = stone.facet_index("girdle_1");
  double top = -1e9, bottom = 1e9;
  for (int v : g.facet_polygons[index]) {
    const auto& p = g.vertices_in_stone[v];
    if (std::atan2(p.y(), p.x()) > 11.0 * kRadPerDeg) {
      top = std::max(top, p.z());
      bottom = std::min(bottom, p.z());
    }
  }
  thinnest = top - bottom;
  EXPECT_NEAR(thinnest, 0.001 * limit_pct / 100 * d, 1e-9);
}

}  // namespace
}  // namespace facetlab::forward
