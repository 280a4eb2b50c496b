#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "forward/stone_geometry.h"
#include "util/error.h"

#if __has_include(<ceres/jet.h>)
#include <ceres/jet.h>
#define FACETLAB_TEST_HAS_JET 1
#endif

namespace facetlab::forward {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

using Params = std::map<std::string, double>;

Material glass() {
  return *named_material("crown_glass");
}

Stone cut(const std::string& type, const Params& parameters = {}) {
  return make_cut(type, parameters, glass());
}

StoneGeometry geometry(const Stone& stone) {
  return compute_geometry(stone.facets, stone.name);
}

const Facet& facet_named(const Stone& stone, const std::string& name) {
  const int index = stone.facet_index(name);
  if (index < 0) throw std::runtime_error("no facet " + name);
  return stone.facets[index];
}

// Angle of a normal from +z, in degrees; atan2 keeps full precision near 0 and 90 deg.
double tilt_from_up_deg(const Eigen::Vector3d& n) {
  return std::atan2(std::hypot(n.x(), n.y()), n.z()) / kDeg;
}

// Area of a regular polygon with `sides` sides and apothem a: sides * a^2 * tan(pi / sides)
// (sides triangles of height a and base 2 a tan(pi / sides)).
double regular_polygon_area_by_apothem(int sides, double apothem_mm) {
  return sides * apothem_mm * apothem_mm * std::tan(kPi / sides);
}

// Distinct vertices when points closer than tolerance count as one: floating-point planes
// that meet in one point of the design (a table corner: table, bezel and two stars) give
// CGAL vertices a few 1e-16 mm apart.
std::vector<Eigen::Vector3d> clustered(const std::vector<Eigen::Vector3d>& points,
                                       double tolerance_mm) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : points) {
    const bool seen = std::any_of(out.begin(), out.end(),
                                  [&](const auto& q) { return (p - q).norm() < tolerance_mm; });
    if (!seen) out.push_back(p);
  }
  return out;
}

// The topology of the solid with vertices closer than tolerance_mm merged: counts, and
// whether every edge borders exactly two facets (a closed surface).
struct Topology {
  int vertices = 0;
  int edges = 0;
  int faces = 0;
  bool closed = true;
};

Topology merged_topology(const StoneGeometry& g, double tolerance_mm) {
  std::vector<Eigen::Vector3d> representatives;
  std::vector<int> cluster_of;
  for (const auto& v : g.vertices_in_stone) {
    int found = -1;
    for (size_t c = 0; c < representatives.size() && found < 0; ++c) {
      if ((representatives[c] - v).norm() < tolerance_mm) found = static_cast<int>(c);
    }
    if (found < 0) {
      found = static_cast<int>(representatives.size());
      representatives.push_back(v);
    }
    cluster_of.push_back(found);
  }
  Topology t;
  std::map<std::pair<int, int>, int> edge_uses;
  for (const auto& polygon : g.facet_polygons) {
    std::vector<int> corners;
    for (int v : polygon) {
      if (corners.empty() || corners.back() != cluster_of[v]) corners.push_back(cluster_of[v]);
    }
    while (corners.size() > 1 && corners.front() == corners.back()) corners.pop_back();
    if (corners.size() < 3) continue;
    ++t.faces;
    for (size_t k = 0; k < corners.size(); ++k) {
      ++edge_uses[std::minmax(corners[k], corners[(k + 1) % corners.size()])];
    }
  }
  t.vertices = static_cast<int>(representatives.size());
  t.edges = static_cast<int>(edge_uses.size());
  for (const auto& [edge, uses] : edge_uses) t.closed = t.closed && uses == 2;
  return t;
}

// A cut's solid: every facet bounds it in an area, and the surface, with vertices a few
// rounding errors apart merged, is a closed polyhedron with V - E + F = 2 (Euler, convex
// polyhedron) and F = the number of facets.
void expect_closed_solid(const Stone& stone, size_t facet_count, const std::string& label) {
  SCOPED_TRACE(label);
  ASSERT_EQ(stone.facets.size(), facet_count);
  const StoneGeometry g = geometry(stone);
  EXPECT_TRUE(g.redundant_facets.empty()) << g.redundant_facets.front();
  double size_mm = 0.0;
  for (const auto& v : g.vertices_in_stone) size_mm = std::max(size_mm, v.norm());
  const Topology t = merged_topology(g, 1e-9 * size_mm);
  EXPECT_EQ(t.vertices - t.edges + t.faces, 2);
  EXPECT_EQ(t.faces, static_cast<int>(facet_count));
  EXPECT_TRUE(t.closed);
  EXPECT_GT(g.volume_mm3, 0.0);
}

// ---------------------------------------------------------------------------------------
// Catalogue and make_cut bookkeeping

TEST(CutsCatalogue, ListsEveryCutWithWellFormedParameters) {
  std::set<std::string> types;
  for (const CutInfo& info : cut_catalogue()) {
    types.insert(info.type);
    EXPECT_FALSE(info.description.empty()) << info.type;
    std::set<std::string> names;
    for (const CutParameterInfo& p : info.parameters) {
      EXPECT_TRUE(names.insert(p.name).second) << info.type << " repeats " << p.name;
      const auto ends_with = [&](const std::string& suffix) {
        return p.name.size() > suffix.size() &&
               p.name.compare(p.name.size() - suffix.size(), suffix.size(), suffix) == 0;
      };
      const bool unit_named =
          (ends_with("_deg") && p.unit == "deg") || (ends_with("_pct") && p.unit == "%") ||
          (ends_with("_mm") && p.unit == "mm") || (p.unit == "count" && p.range.whole_number);
      EXPECT_TRUE(unit_named) << info.type << "." << p.name << " [" << p.unit << "]";
      EXPECT_TRUE(p.range.contains(p.default_value)) << info.type << "." << p.name;
      EXPECT_FALSE(p.meaning.empty());
    }
  }
  EXPECT_EQ(types, (std::set<std::string>{"chaton", "round_brilliant", "square", "flat_square",
                                          "flat_circle", "prism"}));
  EXPECT_NE(find_cut("chaton"), nullptr);
  EXPECT_EQ(find_cut("emerald"), nullptr);
}

TEST(CutsCatalogue, MakeCutRecordsTheCompleteParameterMap) {
  for (const CutInfo& info : cut_catalogue()) {
    const Stone stone = cut(info.type);
    EXPECT_EQ(stone.name, info.type);
    ASSERT_TRUE(stone.cut.has_value());
    EXPECT_EQ(stone.cut->type, info.type);
    ASSERT_EQ(stone.cut->parameters.size(), info.parameters.size());
    for (const CutParameterInfo& p : info.parameters) {
      EXPECT_EQ(stone.cut->parameters.at(p.name), p.default_value) << p.name;
    }
    EXPECT_EQ(stone.material.name, "crown_glass");
    std::set<std::string> names;
    for (const Facet& f : stone.facets) {
      EXPECT_TRUE(names.insert(f.name).second) << info.type << " repeats facet " << f.name;
      EXPECT_FALSE(f.group.empty());
    }
  }
  // A given value replaces its default, the others stay.
  const Stone chaton = cut("chaton", {{"crown_angle_deg", 30.0}});
  EXPECT_EQ(chaton.cut->parameters.at("crown_angle_deg"), 30.0);
  EXPECT_EQ(chaton.cut->parameters.at("pavilion_angle_deg"), 43.0);
}

// Remaking a stone from its recorded parameters gives the same facets (stable names and
// numbers), which is what a file round trip and a fit rely on.
TEST(CutsCatalogue, RecordedParametersReproduceTheStone) {
  const Stone a = cut("round_brilliant", {{"culet_pct", 2.0}, {"girdle_thickness_pct", 3.0}});
  const Stone b = make_cut(a.cut->type, a.cut->parameters, a.material);
  ASSERT_EQ(a.facets.size(), b.facets.size());
  for (size_t i = 0; i < a.facets.size(); ++i) {
    EXPECT_EQ(a.facets[i].name, b.facets[i].name);
    EXPECT_TRUE(a.facets[i].normal_in_stone == b.facets[i].normal_in_stone);
    EXPECT_EQ(a.facets[i].distance_mm, b.facets[i].distance_mm);
  }
}

// ---------------------------------------------------------------------------------------
// Facet counts, names and groups

TEST(CutsFacetCounts, EveryVariantHasTheDocumentedFacets) {
  // chaton: 1 table + 8 crown + 8 pavilion; +8 girdle; +1 culet.
  expect_closed_solid(cut("chaton"), 17, "chaton");
  expect_closed_solid(cut("chaton", {{"girdle_thickness_pct", 2.0}}), 25, "chaton girdle");
  expect_closed_solid(cut("chaton", {{"culet_pct", 5.0}}), 18, "chaton culet");
  expect_closed_solid(cut("chaton", {{"culet_pct", 5.0}, {"girdle_thickness_pct", 2.0}}), 26,
                      "chaton girdle culet");
  // brilliant: 1 + 8 + 8 + 16 + 8 + 16 = 57; +1 culet; +16 or +32 girdle facets.
  expect_closed_solid(cut("round_brilliant"), 57, "brilliant");
  expect_closed_solid(cut("round_brilliant", {{"culet_pct", 2.0}}), 58, "brilliant culet");
  expect_closed_solid(cut("round_brilliant", {{"girdle_thickness_pct", 3.0}}), 73,
                      "brilliant girdle 16");
  expect_closed_solid(
      cut("round_brilliant", {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}}), 89,
      "brilliant girdle 32");
  expect_closed_solid(
      cut("round_brilliant",
          {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}, {"culet_pct", 2.0}}),
      90, "brilliant girdle 32 culet");
  // square: 1 + 4 + 4; +4 girdle; +1 culet.
  expect_closed_solid(cut("square"), 9, "square");
  expect_closed_solid(cut("square", {{"girdle_thickness_pct", 5.0}}), 13, "square girdle");
  expect_closed_solid(cut("square", {{"culet_pct", 5.0}}), 10, "square culet");
  expect_closed_solid(cut("flat_square"), 6, "flat_square");
  expect_closed_solid(cut("flat_circle"), 66, "flat_circle 64");  // 2 + 64 sides
  expect_closed_solid(cut("flat_circle", {{"sides", 3.0}}), 5, "flat_circle 3");
  expect_closed_solid(cut("prism"), 5, "prism");
}

TEST(CutsFacetCounts, NamesAndGroupsAreStable) {
  const Stone chaton = cut("chaton", {{"girdle_thickness_pct", 2.0}, {"culet_pct", 3.0}});
  std::vector<std::string> expected = {"table"};
  for (const char* stem : {"crown", "girdle", "pavilion"}) {
    for (int k = 1; k <= 8; ++k) expected.push_back(std::string(stem) + "_" + std::to_string(k));
  }
  expected.push_back("culet");
  ASSERT_EQ(chaton.facets.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(chaton.facets[i].name, expected[i]);
    const std::string stem = expected[i].substr(0, expected[i].find('_'));
    EXPECT_EQ(chaton.facets[i].group, stem);
  }
  const Stone brilliant = cut("round_brilliant");
  EXPECT_EQ(facet_named(brilliant, "bezel_8").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "star_1").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "upper_girdle_16").group, "crown");
  EXPECT_EQ(facet_named(brilliant, "pavilion_1").group, "pavilion");
  EXPECT_EQ(facet_named(brilliant, "lower_girdle_16").group, "pavilion");
  const Stone prism = cut("prism");
  for (const char* name : {"hypotenuse", "leg_a", "leg_b", "end_a", "end_b"}) {
    EXPECT_GE(prism.facet_index(name), 0) << name;
  }
}

// ---------------------------------------------------------------------------------------
// Volumes and areas against closed forms

TEST(CutsVolume, FlatSquareIsABox) {
  const double s = 4.0, t = 0.7;
  const StoneGeometry g = geometry(cut("flat_square", {{"side_mm", s}, {"thickness_mm", t}}));
  EXPECT_NEAR(g.volume_mm3, s * s * t, 1e-12);                    // box
  EXPECT_NEAR(g.surface_area_mm2, 2 * s * s + 4 * s * t, 1e-12);  // two faces + four sides
}

TEST(CutsVolume, FlatCircleIsARegularPolygonPrism) {
  const double d = 6.0, t = 1.3;
  for (int n : {3, 7, 64}) {
    const StoneGeometry g = geometry(
        cut("flat_circle", {{"diameter_mm", d}, {"thickness_mm", t}, {"sides", double(n)}}));
    // Inscribed n-gon, circumradius R: area = n/2 R^2 sin(2 pi / n), side 2 R sin(pi / n).
    const double r = d / 2;
    const double area = 0.5 * n * r * r * std::sin(2 * kPi / n);
    EXPECT_NEAR(g.volume_mm3, area * t, 1e-11) << n;
    EXPECT_NEAR(g.surface_area_mm2, 2 * area + n * 2 * r * std::sin(kPi / n) * t, 1e-11) << n;
    // The corners lie on the circle of diameter D.
    for (const auto& v : g.vertices_in_stone) EXPECT_NEAR(std::hypot(v.x(), v.y()), r, 1e-12);
  }
}

TEST(CutsVolume, PrismIsHalfACuboid) {
  const double leg = 3.0, length = 8.0;
  const Stone stone = cut("prism", {{"leg_mm", leg}, {"length_mm", length}});
  const StoneGeometry g = geometry(stone);
  // Triangle area leg^2 / 2 times the length; surface: two triangles + two leg faces +
  // the hypotenuse face (width leg sqrt 2).
  EXPECT_NEAR(g.volume_mm3, leg * leg / 2 * length, 1e-12);
  EXPECT_NEAR(g.surface_area_mm2, leg * leg + length * (2 * leg + leg * std::sqrt(2.0)), 1e-12);
  // Bounding box centred at the origin, hypotenuse up: x in [-leg/sqrt2, leg/sqrt2],
  // z in [-leg/(2 sqrt2), leg/(2 sqrt2)].
  Eigen::Vector3d lo = g.vertices_in_stone[0], hi = lo;
  for (const auto& v : g.vertices_in_stone) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_NEAR(hi.x(), leg / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(lo.x(), -leg / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(hi.z(), leg / (2 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(lo.z(), -leg / (2 * std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(hi.y(), length / 2, 1e-12);
  // The legs meet at a right angle, each at 45 deg to the hypotenuse (thesis ch. 7.4).
  const Eigen::Vector3d a = facet_named(stone, "leg_a").normal_in_stone;
  const Eigen::Vector3d b = facet_named(stone, "leg_b").normal_in_stone;
  EXPECT_NEAR(a.dot(b), 0.0, 1e-15);
  EXPECT_NEAR(tilt_from_up_deg(a), 135.0, 1e-12);
  EXPECT_NEAR(tilt_from_up_deg(b), 135.0, 1e-12);
}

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
  const double h_crown = a * (1 - t) * std::tan(crown_deg * kDeg);
  const double h_pavilion = a * (1 - c) * std::tan(pavilion_deg * kDeg);
  const double volume = h_crown / 3 * area_a * (1 + t + t * t) +
                        h_pavilion / 3 * area_a * (1 + c + c * c) + area_a * g;
  const double area = area_a * t * t + area_a * (1 - t * t) / std::cos(crown_deg * kDeg) +
                      area_a * (1 - c * c) / std::cos(pavilion_deg * kDeg) + area_a * c * c +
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
    const double h_crown = k.s / 2 * (1 - t) * std::tan(k.crown * kDeg);
    const double h_pavilion = k.s / 2 * (1 - c) * std::tan(k.pavilion * kDeg);
    const double volume = h_crown / 3 * base * (1 + t + t * t) +
                          h_pavilion / 3 * base * (1 + c + c * c) + base * gird;
    const double area = base * t * t + base * (1 - t * t) / std::cos(k.crown * kDeg) +
                        base * (1 - c * c) / std::cos(k.pavilion * kDeg) + base * c * c +
                        4 * k.s * gird;
    SCOPED_TRACE(k.crown);
    EXPECT_NEAR(g.volume_mm3, volume, 1e-11 * volume);
    EXPECT_NEAR(g.surface_area_mm2, area, 1e-11 * area);
  }
}

// The square of thesis ch. 9.4.2: opposite upper facets, and opposite lower facets, meet at
// 96 deg (the apex angle of the cross-section), the table side is 0.46 of the stone side.
TEST(CutsVolume, SquareDefaultsAreTheSeedSquare) {
  const Stone stone = cut("square");
  for (const char* tier : {"crown", "pavilion"}) {
    const Eigen::Vector3d a = facet_named(stone, std::string(tier) + "_1").normal_in_stone;
    const Eigen::Vector3d b = facet_named(stone, std::string(tier) + "_3").normal_in_stone;
    // Angle inside the wedge of two planes = 180 deg - angle between their outward normals.
    EXPECT_NEAR(180.0 - std::acos(a.dot(b)) / kDeg, 96.0, 1e-12) << tier;
  }
  const StoneGeometry g = geometry(stone);
  double table_half_side = 0.0;
  for (int v : g.facet_polygons[stone.facet_index("table")]) {
    table_half_side = std::max(table_half_side, std::abs(g.vertices_in_stone[v].x()));
  }
  EXPECT_NEAR(2 * table_half_side / 5.0, 0.46, 1e-12);
}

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
  const double a = crown_deg * kDeg, b = pavilion_deg * kDeg;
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
    const double tolerance = 1e-9 * k.d * (1 + std::tan(k.pavilion * kDeg));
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
  EXPECT_NEAR(top, (1 - t) / 2 * std::tan(34.5 * kDeg) * d, 1e-12);
  EXPECT_NEAR(bottom, -std::tan(40.75 * kDeg) * d / 2, 1e-12);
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
      regular_polygon_area_by_apothem(8, apothem) * apothem * std::tan(40.75 * kDeg) / 3;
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

TEST(CutsEuler, FlatsAndPrismSweeps) {
  for (double thickness : {0.01, 1.0, 50.0}) {
    expect_closed_solid(cut("flat_square", {{"thickness_mm", thickness}}), 6, "flat_square");
    for (double sides : {3.0, 4.0, 17.0, 64.0, 256.0}) {
      expect_closed_solid(cut("flat_circle", {{"thickness_mm", thickness}, {"sides", sides}}),
                          2 + static_cast<size_t>(sides), "flat_circle");
    }
    expect_closed_solid(cut("prism", {{"length_mm", thickness}}), 5, "prism");
  }
}

// ---------------------------------------------------------------------------------------
// Tier angles and symmetry

TEST(CutsAngles, TierNormalsHaveTheGivenAngles) {
  for (double crown : {1.0, 40.0, 89.0}) {
    for (double pavilion : {1.0, 43.0, 89.0}) {
      const Stone chaton = cut("chaton", {{"crown_angle_deg", crown},
                                          {"pavilion_angle_deg", pavilion},
                                          {"girdle_thickness_pct", 2.0}});
      const Stone brilliant =
          cut("round_brilliant", {{"crown_angle_deg", crown}, {"pavilion_angle_deg", pavilion}});
      const Stone square =
          cut("square", {{"crown_angle_deg", crown}, {"pavilion_angle_deg", pavilion}});
      for (const Stone* stone : {&chaton, &brilliant, &square}) {
        for (const Facet& f : stone->facets) {
          const bool crown_main = f.name.rfind("crown_", 0) == 0 || f.name.rfind("bezel_", 0) == 0;
          const bool pavilion_main = f.name.rfind("pavilion_", 0) == 0;
          const double tilt = tilt_from_up_deg(f.normal_in_stone);
          if (crown_main) {
            EXPECT_NEAR(tilt, crown, 1e-12) << stone->name << " " << f.name;
          }
          if (pavilion_main) {
            EXPECT_NEAR(180.0 - tilt, pavilion, 1e-12) << f.name;
          }
          if (f.group == "girdle") {
            EXPECT_EQ(f.normal_in_stone.z(), 0.0) << f.name;
          }
          if (f.group == "table") {
            EXPECT_TRUE(f.normal_in_stone == Eigen::Vector3d::UnitZ());
          }
          EXPECT_NEAR(f.normal_in_stone.norm(), 1.0, 1e-15) << f.name;
        }
      }
    }
  }
  // Crown facet k + 1 of the chaton faces azimuth k * 45 deg.
  const Stone chaton = cut("chaton");
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d n = facet_named(chaton, "crown_" + std::to_string(k + 1)).normal_in_stone;
    EXPECT_NEAR(std::remainder(std::atan2(n.y(), n.x()) / kDeg - 45.0 * k, 360.0), 0.0, 1e-12);
  }
}

// Every facet maps onto a facet of the same group under `transform`, and no two onto one.
void expect_symmetric(const Stone& stone, const Eigen::Matrix3d& transform,
                      const std::string& label) {
  SCOPED_TRACE(label);
  std::set<int> images;
  for (const Facet& f : stone.facets) {
    const Eigen::Vector3d n = transform * f.normal_in_stone;
    int match = -1;
    for (size_t j = 0; j < stone.facets.size(); ++j) {
      const Facet& other = stone.facets[j];
      if ((other.normal_in_stone - n).norm() < 1e-12 &&
          std::abs(other.distance_mm - f.distance_mm) < 1e-12) {
        match = static_cast<int>(j);
      }
    }
    ASSERT_GE(match, 0) << f.name << " has no image";
    EXPECT_EQ(stone.facets[match].group, f.group) << f.name;
    images.insert(match);
  }
  EXPECT_EQ(images.size(), stone.facets.size());
}

TEST(CutsSymmetry, RotationsAndMirrorsMapFacetsToFacets) {
  const Eigen::Matrix3d turn_45 = Eigen::AngleAxisd(kPi / 4, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d turn_90 = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).matrix();
  const Eigen::Matrix3d mirror_y = Eigen::Vector3d(1, -1, 1).asDiagonal();
  const Stone chaton = cut("chaton", {{"girdle_thickness_pct", 3.0}, {"culet_pct", 5.0}});
  expect_symmetric(chaton, turn_45, "chaton 45");
  expect_symmetric(chaton, mirror_y, "chaton mirror");
  // The image of crown_k under +45 deg is crown_{k+1}.
  for (int k = 1; k <= 8; ++k) {
    const Eigen::Vector3d n =
        turn_45 * facet_named(chaton, "crown_" + std::to_string(k)).normal_in_stone;
    const Eigen::Vector3d m =
        facet_named(chaton, "crown_" + std::to_string(k % 8 + 1)).normal_in_stone;
    EXPECT_LT((n - m).norm(), 1e-15);
  }
  const Stone brilliant =
      cut("round_brilliant",
          {{"girdle_thickness_pct", 3.0}, {"girdle_facets", 32.0}, {"culet_pct", 2.0}});
  expect_symmetric(brilliant, turn_45, "brilliant 45");
  expect_symmetric(brilliant, mirror_y, "brilliant mirror");
  const Stone square = cut("square", {{"girdle_thickness_pct", 3.0}});
  expect_symmetric(square, turn_90, "square 90");
  expect_symmetric(square, mirror_y, "square mirror");
}

// ---------------------------------------------------------------------------------------
// Bad parameters

std::string error_of(const std::string& type, const Params& parameters,
                     const Material& material = glass()) {
  try {
    make_cut(type, parameters, material);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CutsErrors, BadParametersThrowOneLineInputErrors) {
  EXPECT_EQ(error_of("chaton", {{"crown_angle_deg", 95.0}}),
            "cut chaton: parameter 'crown_angle_deg' = 95: must be in (0, 90)");
  EXPECT_EQ(error_of("chaton", {{"crown_angle_deg", 0.0}}),
            "cut chaton: parameter 'crown_angle_deg' = 0: must be in (0, 90)");
  EXPECT_EQ(error_of("chaton", {{"table_pct", 100.0}}),
            "cut chaton: parameter 'table_pct' = 100: must be in (0, 100)");
  EXPECT_EQ(error_of("chaton", {{"girdle_thickness_pct", -1.0}}),
            "cut chaton: parameter 'girdle_thickness_pct' = -1: must be in [0, 100]");
  EXPECT_EQ(error_of("chaton", {{"girdle_diameter_mm", std::nan("")}}),
            "cut chaton: parameter 'girdle_diameter_mm' = nan: must be in (0, 1000]");
  EXPECT_EQ(error_of("square", {{"side_mm", HUGE_VAL}}),
            "cut square: parameter 'side_mm' = inf: must be in (0, 1000]");
  EXPECT_EQ(error_of("flat_circle", {{"sides", 6.5}}),
            "cut flat_circle: parameter 'sides' = 6.5: must be a whole number in [3, 1024]");
  EXPECT_EQ(error_of("flat_circle", {{"sides", 2.0}}),
            "cut flat_circle: parameter 'sides' = 2: must be a whole number in [3, 1024]");
  EXPECT_EQ(error_of("prism", {{"leg_mm", -3.0}}),
            "cut prism: parameter 'leg_mm' = -3: must be in (0, 1000]");
  EXPECT_EQ(error_of("chaton", {{"crown_deg", 40.0}}),
            "cut chaton: parameter 'crown_deg': unknown; chaton has girdle_diameter_mm, "
            "crown_angle_deg, pavilion_angle_deg, table_pct, girdle_thickness_pct, culet_pct");
  EXPECT_EQ(error_of("emerald", {}),
            "cut: type 'emerald': unknown; known types: chaton, round_brilliant, square, "
            "flat_square, flat_circle, prism");
  Material bad = glass();
  bad.absorption.constant_per_mm = -1.0;
  EXPECT_EQ(error_of("prism", {}, bad),
            "cut prism: material: absorption_per_mm must be a finite number >= 0");
}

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
    if (std::atan2(p.y(), p.x()) > 11.0 * kDeg) {
      top = std::max(top, p.z());
      bottom = std::min(bottom, p.z());
    }
  }
  thinnest = top - bottom;
  EXPECT_NEAR(thinnest, 0.001 * limit_pct / 100 * d, 1e-9);
}

// ---------------------------------------------------------------------------------------
// The templated planes

void expect_same_bits(const std::vector<Plane<double>>& planes, const std::vector<Facet>& facets) {
  ASSERT_EQ(planes.size(), facets.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(planes[i].normal[c], facets[i].normal_in_stone[c]);
    EXPECT_EQ(planes[i].distance_mm, facets[i].distance_mm);
  }
}

TEST(CutsTemplate, DoublePlanesEqualTheFacetsBitForBit) {
  const Params chaton = {
      {"crown_angle_deg", 33.3}, {"girdle_thickness_pct", 2.5}, {"culet_pct", 4.0}};
  expect_same_bits(chaton_planes(chaton_parameters(cut("chaton", chaton).cut->parameters)),
                   cut("chaton", chaton).facets);
  const Params brilliant = {{"table_pct", 54.0}, {"girdle_thickness_pct", 3.0}, {"culet_pct", 1.0}};
  expect_same_bits(round_brilliant_planes(round_brilliant_parameters(
                       cut("round_brilliant", brilliant).cut->parameters)),
                   cut("round_brilliant", brilliant).facets);
  const Params square = {{"girdle_thickness_pct", 2.0}, {"culet_pct", 3.0}};
  expect_same_bits(square_planes(square_parameters(cut("square", square).cut->parameters)),
                   cut("square", square).facets);
  expect_same_bits(flat_square_planes(flat_square_parameters(cut("flat_square").cut->parameters)),
                   cut("flat_square").facets);
  expect_same_bits(flat_circle_planes(flat_circle_parameters(cut("flat_circle").cut->parameters)),
                   cut("flat_circle").facets);
  expect_same_bits(prism_planes(prism_parameters(cut("prism").cut->parameters)),
                   cut("prism").facets);
}

#ifdef FACETLAB_TEST_HAS_JET
// With ceres::Jet the same construction gives the same values (bit for bit for the chaton,
// whose value parts run the same scalar double operations) and derivatives that match closed forms:
// chaton table height z_T = a (1 - t) tan(crown) -> dz_T/dt = -a tan(crown),
// dz_T/dcrown = a (1 - t) / cos^2(crown); crown normal z = cos(crown) -> d/dcrown = -sin.
TEST(CutsTemplate, JetPlanesCarryValuesAndDerivatives) {
  using Jet = ceres::Jet<double, 2>;
  const ChatonParameters<double> plain = chaton_parameters(cut("chaton").cut->parameters);
  ChatonParameters<Jet> p;
  p.girdle_diameter_mm = Jet(plain.girdle_diameter_mm);
  p.crown_angle_rad = Jet(plain.crown_angle_rad, 0);
  p.pavilion_angle_rad = Jet(plain.pavilion_angle_rad);
  p.table_fraction = Jet(plain.table_fraction, 1);
  const std::vector<Plane<Jet>> planes = chaton_planes(p);
  const std::vector<Plane<double>> reference = chaton_planes(plain);
  ASSERT_EQ(planes.size(), reference.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(planes[i].normal[c].a, reference[i].normal[c]);
    EXPECT_EQ(planes[i].distance_mm.a, reference[i].distance_mm);
  }
  const double a = plain.girdle_diameter_mm / 2 * std::cos(kPi / 8);
  const double crown = plain.crown_angle_rad, t = plain.table_fraction;
  EXPECT_NEAR(planes[0].distance_mm.v[1], -a * std::tan(crown), 1e-14);
  EXPECT_NEAR(planes[0].distance_mm.v[0], a * (1 - t) / std::pow(std::cos(crown), 2), 1e-14);
  EXPECT_NEAR(planes[1].normal.z().v[0], -std::sin(crown), 1e-15);

  // The brilliant too: values match, and the unit normals stay unit to first order
  // (d|n|^2 = 2 n . dn = 0), which the normalised cross products must honour.
  const RoundBrilliantParameters<double> plain_b =
      round_brilliant_parameters(cut("round_brilliant").cut->parameters);
  RoundBrilliantParameters<Jet> b;
  b.girdle_diameter_mm = Jet(plain_b.girdle_diameter_mm);
  b.crown_angle_rad = Jet(plain_b.crown_angle_rad, 0);
  b.pavilion_angle_rad = Jet(plain_b.pavilion_angle_rad, 1);
  b.table_fraction = Jet(plain_b.table_fraction);
  b.star_length_fraction = Jet(plain_b.star_length_fraction);
  b.lower_girdle_fraction = Jet(plain_b.lower_girdle_fraction);
  const std::vector<Plane<Jet>> jet_b = round_brilliant_planes(b);
  const std::vector<Plane<double>> ref_b = round_brilliant_planes(plain_b);
  ASSERT_EQ(jet_b.size(), 57u);
  for (size_t i = 0; i < jet_b.size(); ++i) {
    // Eigen vectorises the double cross products and norms but not the Jet ones, so the sums
    // may round differently: equal to a few ulps.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(jet_b[i].normal[c].a, ref_b[i].normal[c], 1e-15);
    EXPECT_NEAR(jet_b[i].distance_mm.a, ref_b[i].distance_mm, 1e-14);
    for (int d = 0; d < 2; ++d) {
      double n_dot_dn = 0.0;
      for (int c = 0; c < 3; ++c) n_dot_dn += jet_b[i].normal[c].a * jet_b[i].normal[c].v[d];
      EXPECT_NEAR(n_dot_dn, 0.0, 1e-14);
    }
  }
  // A star plane depends on the crown angle but not on the pavilion angle.
  EXPECT_EQ(jet_b[9].distance_mm.v[1], 0.0);
  EXPECT_NE(jet_b[9].distance_mm.v[0], 0.0);
}
#endif

}  // namespace
}  // namespace facetlab::forward
