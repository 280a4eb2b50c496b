#include "forward/polygon2.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>

// Reference: CGAL, exactly (tests/forward/exact_polygons.h).
#include "tests/forward/exact_polygons.h"

namespace facetlab::forward {
namespace {

// Worst errors go into the test XML (--gtest_output=xml) in full precision.
std::string scientific(double value) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << value;
  return out.str();
}

// Exact area of a intersect b, by CGAL (tests/forward/exact_polygons.h).
double exact_intersection_area(const ConvexPolygon2& a, const ConvexPolygon2& b) {
  return test::exact_intersection_area(a.vertices, b.vertices);
}

ConvexPolygon2 square(double low, double high) {
  return labelled_polygon({{low, low}, {high, low}, {high, high}, {low, high}});
}

// Labels that name the polygon (0 or 1) and the side, so a result side's origin is known.
ConvexPolygon2 with_side_ids(ConvexPolygon2 p, int polygon_id) {
  for (size_t k = 0; k < p.vertices.size(); ++k) {
    p.side_labels[k] = SideLabel{polygon_id * 1000 + static_cast<int>(k), 5000};
  }
  return p;
}

// A random convex polygon: 3..12 points at sorted random angles on a random rotated ellipse
// (angles at least 0.05 rad apart so that rounding cannot make a corner reflex).
ConvexPolygon2 random_convex(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> count(3, 12);
  const int n = count(rng);
  std::vector<double> angle;
  while (static_cast<int>(angle.size()) < n) {
    const double candidate = 2 * M_PI * unit(rng);
    bool far = true;
    for (double a : angle) {
      const double gap = std::abs(std::remainder(a - candidate, 2 * M_PI));
      far &= gap > 0.05;
    }
    if (far) angle.push_back(candidate);
  }
  std::sort(angle.begin(), angle.end());
  const Eigen::Vector2d center(scale * (unit(rng) - 0.5), scale * (unit(rng) - 0.5));
  const double a = scale * (0.2 + unit(rng)), b = scale * (0.2 + unit(rng));
  const double rotation = 2 * M_PI * unit(rng);
  std::vector<Eigen::Vector2d> v;
  for (double t : angle) {
    const Eigen::Vector2d e(a * std::cos(t), b * std::sin(t));
    v.push_back(center + Eigen::Vector2d(std::cos(rotation) * e.x() - std::sin(rotation) * e.y(),
                                         std::sin(rotation) * e.x() + std::cos(rotation) * e.y()));
  }
  return labelled_polygon(v);
}

// The convex hull of a few random points of a small integer grid: vertices and sides of two
// such polygons coincide or touch often, the degenerate cases of clipping.
ConvexPolygon2 random_grid_convex(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> coordinate(0, 6);
  for (;;) {
    std::vector<Eigen::Vector2d> points;
    for (int k = 0; k < 6; ++k) {
      const double x = coordinate(rng);
      points.emplace_back(x, coordinate(rng));
    }
    const std::vector<Eigen::Vector2d> hull = test::exact_convex_hull(points);
    if (hull.size() < 3) continue;
    return labelled_polygon(hull);
  }
}

bool has_vertex(const ConvexPolygon2& p, const Eigen::Vector2d& v) {
  return std::any_of(p.vertices.begin(), p.vertices.end(),
                     [&](const auto& q) { return (q - v).norm() < 1e-15; });
}

// Every side of `result` must lie on the line of the input side its label names.
void expect_labels_on_their_lines(const ConvexPolygon2& result, const ConvexPolygon2& a,
                                  const ConvexPolygon2& b, double tolerance) {
  const size_t n = result.vertices.size();
  for (size_t k = 0; k < n; ++k) {
    const SideLabel label = result.side_labels[k];
    const int polygon_id = label.facet_a / 1000;
    const size_t side = static_cast<size_t>(label.facet_a % 1000);
    const ConvexPolygon2& source = polygon_id == 0 ? a : b;
    ASSERT_LT(side, source.vertices.size());
    const HalfPlane2 line{
        source.vertices[side], source.vertices[(side + 1) % source.vertices.size()], {}};
    EXPECT_LE(std::abs(signed_distance(line, result.vertices[k])), tolerance);
    EXPECT_LE(std::abs(signed_distance(line, result.vertices[(k + 1) % n])), tolerance);
  }
}

TEST(Polygon2Area, ShoelaceAndCentroidClosedForms) {
  // Right triangle with legs 3 and 4: area 6, centroid at the vertex mean (1, 4/3).
  const auto triangle = labelled_polygon({{0, 0}, {3, 0}, {0, 4}});
  EXPECT_DOUBLE_EQ(area(triangle), 6.0);
  EXPECT_NEAR((centroid(triangle) - Eigen::Vector2d(1.0, 4.0 / 3.0)).norm(), 0.0, 1e-15);
  // Clockwise order gives the negative area.
  EXPECT_DOUBLE_EQ(signed_area({{0, 0}, {0, 4}, {3, 0}}), -6.0);
  // An L-free trapezoid (0,0),(4,0),(3,2),(1,2): area (4 + 2) / 2 * 2 = 6, centroid
  // y = h (b1 + 2 b2) / (3 (b1 + b2)) = 2 (4 + 4) / 18 = 8/9, x = 2 by symmetry.
  const auto trapezoid = labelled_polygon({{0, 0}, {4, 0}, {3, 2}, {1, 2}});
  EXPECT_DOUBLE_EQ(area(trapezoid), 6.0);
  EXPECT_NEAR((centroid(trapezoid) - Eigen::Vector2d(2.0, 8.0 / 9.0)).norm(), 0.0, 1e-15);
  // A unit square 1e8 from the origin: summing relative to the first vertex keeps it 1.
  const auto far =
      labelled_polygon({{1e8, 1e8}, {1e8 + 1, 1e8}, {1e8 + 1, 1e8 + 1}, {1e8, 1e8 + 1}});
  EXPECT_EQ(area(far), 1.0);
  EXPECT_EQ(area(ConvexPolygon2{}), 0.0);
  // Zero area: the vertex mean.
  EXPECT_NEAR((centroid(labelled_polygon({{0, 0}, {1, 0}, {2, 0}})) - Eigen::Vector2d(1, 0)).norm(),
              0.0, 1e-15);
}

TEST(Polygon2Clip, HalfPlaneCutsAndLabelsNewSide) {
  const SideLabel cut_label = SideLabel::stone_edge(7, 3);
  EXPECT_EQ(cut_label, (SideLabel{3, 7}));
  // Keep x < 1 (left of the upward line x = 1) of the square [0, 2]^2.
  const auto square02 = with_side_ids(square(0, 2), 0);
  const auto half =
      clip(square02, {{1, 0}, {1, 2}, cut_label}, default_tolerance(square02, square02));
  ASSERT_EQ(half.vertices.size(), 4u);
  EXPECT_DOUBLE_EQ(area(half), 2.0);
  for (const Eigen::Vector2d& v : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0),
                                   Eigen::Vector2d(1, 2), Eigen::Vector2d(0, 2)}) {
    EXPECT_TRUE(has_vertex(half, v)) << v.transpose();
  }
  int cut_sides = 0;
  for (size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = half.vertices[k], b = half.vertices[(k + 1) % 4];
    if (a.x() == 1 && b.x() == 1) {
      EXPECT_EQ(half.side_labels[k], cut_label);
      ++cut_sides;
    } else {
      EXPECT_EQ(half.side_labels[k].facet_b, 5000);  // an original side
    }
  }
  EXPECT_EQ(cut_sides, 1);
}

TEST(Polygon2Clip, VerticesOnTheLineMakeNoDuplicates) {
  const auto sq = square(0, 2);
  const ClipTolerance tol = default_tolerance(sq, sq);
  // The diagonal through (0,0) and (2,2), keeping the lower right: a triangle, area 2.
  const auto triangle = clip(sq, {{0, 0}, {2, 2}, SideLabel{1, 2}}, tol);
  ASSERT_EQ(triangle.vertices.size(), 3u);
  EXPECT_DOUBLE_EQ(area(triangle), 2.0);
  // The diagonal's side carries the clip label; the other two keep theirs.
  int labelled = 0;
  for (const auto& l : triangle.side_labels) labelled += l == SideLabel{1, 2};
  EXPECT_EQ(labelled, 1);
  // A line along a side, keeping the square: unchanged, labels kept; keeping the outside:
  // empty (the square touches it only along the side).
  const auto same = clip(sq, {{0, 0}, {2, 0}, SideLabel{1, 2}}, tol);
  EXPECT_EQ(same.vertices, sq.vertices);
  EXPECT_EQ(same.side_labels, sq.side_labels);
  EXPECT_TRUE(clip(sq, {{2, 0}, {0, 0}, SideLabel{1, 2}}, tol).empty());
  // A line through one corner only, square on its kept side: unchanged.
  EXPECT_EQ(clip(sq, {{2, 0}, {4, 2}, {}}, tol).vertices.size(), 4u);
  // A vertex 1e-15 beyond the line counts as on it: no near-duplicate pair appears.
  const auto nudged = labelled_polygon({{0, 0}, {2, 0}, {1 + 1e-15, 1}, {0, 2}});
  const auto cut = clip(nudged, {{1, -5}, {1, 5}, {}}, tol);
  for (size_t k = 0; k < cut.vertices.size(); ++k) {
    EXPECT_GT((cut.vertices[k] - cut.vertices[(k + 1) % cut.vertices.size()]).norm(), 1e-3);
  }
  EXPECT_NEAR(area(cut), 1.5, 1e-14);  // (0,0),(1,0),(1,1),(0,2): 1 + 0.5 by the shoelace
}

TEST(Polygon2Clip, ReversedLineGivesExactlyOppositeDistances) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coordinate(-10, 10);
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector2d a(coordinate(rng), coordinate(rng)), b(coordinate(rng), coordinate(rng));
    const Eigen::Vector2d p(coordinate(rng), coordinate(rng));
    EXPECT_EQ(signed_distance({a, b, {}}, p), -signed_distance({b, a, {}}, p));
  }
}

TEST(Polygon2Clip, TwoHalvesTileThePolygonSharingVertices) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> coordinate(-1, 1);
  for (int trial = 0; trial < 500; ++trial) {
    const auto p = random_convex(rng, 1.0);
    const Eigen::Vector2d a(coordinate(rng), coordinate(rng)), b(coordinate(rng), coordinate(rng));
    const ClipTolerance tol = default_tolerance(p, p);
    const auto left = clip(p, {a, b, SideLabel{1, 2}}, tol);
    const auto right = clip(p, {b, a, SideLabel{1, 2}}, tol);
    // Conservation: the halves' areas add up to the whole to rounding.
    EXPECT_NEAR(area(left) + area(right), area(p), 1e-14 * area(p));
    // The cut's two end points are vertices of both halves, bit for bit.
    for (size_t k = 0; k < left.vertices.size(); ++k) {
      if (left.side_labels[k] != SideLabel{1, 2}) continue;
      for (const auto& v : {left.vertices[k], left.vertices[(k + 1) % left.vertices.size()]}) {
        EXPECT_TRUE(std::find(right.vertices.begin(), right.vertices.end(), v) !=
                    right.vertices.end());
      }
    }
  }
}

TEST(Polygon2Intersect, MatchesCgalOnRandomConvexPairs) {
  std::mt19937_64 rng(2024);
  double worst_relative = 0.0;
  int nonempty = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const auto a = with_side_ids(random_convex(rng, 1.0), 0);
    const auto b = with_side_ids(random_convex(rng, 1.0), 1);
    const auto result = intersect(a, b);
    const double exact = exact_intersection_area(a, b);
    const double smaller_input = std::min(area(a), area(b));
    // Relative to the exact area; intersections much smaller than the inputs are measured
    // against the smaller input, since their rounding is set by the inputs' size.
    const double reference = std::max(exact, 1e-3 * smaller_input);
    const double relative = std::abs(area(result) - exact) / reference;
    worst_relative = std::max(worst_relative, relative);
    EXPECT_LE(relative, 1e-12) << "trial " << trial << ": exact " << exact;
    if (result.empty()) continue;
    ++nonempty;
    EXPECT_TRUE(is_convex_ccw(result, default_tolerance(a, b).length)) << "trial " << trial;
    expect_labels_on_their_lines(result, a, b, 1e-12);
  }
  EXPECT_GT(nonempty, 1000);  // the sample exercises real intersections
  RecordProperty("worst_relative_area_error", scientific(worst_relative));
}

TEST(Polygon2Intersect, MatchesCgalOnDegenerateGridPairs) {
  // Shared sides, shared corners, a corner on a side, identical polygons, nesting.
  std::mt19937_64 rng(77);
  int touching = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const auto a = with_side_ids(random_grid_convex(rng), 0);
    // Every tenth pair is one polygon twice.
    const auto b = with_side_ids(trial % 10 == 0 ? a : random_grid_convex(rng), 1);
    const auto result = intersect(a, b);
    const double exact = exact_intersection_area(a, b);
    EXPECT_NEAR(area(result), exact, 1e-12 * std::max(exact, 1.0)) << "trial " << trial;
    if (exact == 0.0) {
      ++touching;
      EXPECT_TRUE(result.empty()) << "trial " << trial;
    }
    if (!result.empty()) {
      // No near-duplicate vertices survive.
      for (size_t k = 0; k < result.vertices.size(); ++k) {
        EXPECT_GT((result.vertices[k] - result.vertices[(k + 1) % result.vertices.size()]).norm(),
                  1e-9);
      }
      expect_labels_on_their_lines(result, a, b, 1e-12);
    }
  }
  EXPECT_GT(touching, 10);
}

TEST(Polygon2Intersect, IdenticalAndNestedPolygons) {
  const auto outer = with_side_ids(square(0, 4), 0);
  const auto inner = with_side_ids(labelled_polygon({{1, 1}, {3, 1}, {2, 3}}), 1);
  // Identical: the subject comes back unchanged, its own labels kept.
  const auto same = intersect(outer, with_side_ids(square(0, 4), 1));
  EXPECT_EQ(same.vertices, outer.vertices);
  EXPECT_EQ(same.side_labels, outer.side_labels);
  // Nested: the inner polygon, whichever is the subject; the labels follow the inner one.
  const auto a = intersect(outer, inner);
  EXPECT_DOUBLE_EQ(area(a), 2.0);  // base 2, height 2
  for (const auto& l : a.side_labels) EXPECT_EQ(l.facet_a / 1000, 1);
  EXPECT_EQ(intersect(inner, outer).vertices, inner.vertices);
  // Disjoint, and sharing only a side: empty.
  EXPECT_TRUE(intersect(outer, square(5, 6)).empty());
  EXPECT_TRUE(intersect(square(0, 1), labelled_polygon({{1, 0}, {2, 0}, {2, 1}, {1, 1}})).empty());
}

TEST(Polygon2Intersect, DegenerateInputsAndTinyResults) {
  const auto sq = square(0, 1);
  EXPECT_TRUE(intersect(labelled_polygon({{0, 0}, {1, 1}}), sq).empty());
  EXPECT_TRUE(intersect(sq, labelled_polygon({{0, 0}, {1, 1}})).empty());
  // A sliver of width 1e-14 inside the unit square: area 1e-14 < 1e-13 (kClipAreaRelative)
  // x scale^2 (scale = diagonal sqrt 2), so the default tolerance drops it ...
  const auto sliver =
      labelled_polygon({{0.2, 0.5}, {0.8, 0.5}, {0.8, 0.5 + 1e-14}, {0.2, 0.5 + 1e-14}});
  EXPECT_TRUE(intersect(sq, sliver).empty());
  // ... while a zero area limit keeps it (clipping is exact here: the sliver lies inside).
  const double width = (0.5 + 1e-14) - 0.5;  // 1e-14 as rounded into the coordinates
  EXPECT_NEAR(area(intersect(sliver, sq, ClipTolerance{1e-16, 0.0})), 0.6 * width, 1e-20);
}

TEST(Polygon2Convexity, AcceptsConvexCcwOnly) {
  EXPECT_TRUE(is_convex_ccw(square(0, 1), 1e-12));
  EXPECT_FALSE(is_convex_ccw(labelled_polygon({{0, 0}, {0, 1}, {1, 1}, {1, 0}}), 1e-12));  // CW
  EXPECT_FALSE(is_convex_ccw(labelled_polygon({{0, 0}, {2, 0}, {1, 0.5}, {2, 2}, {0, 2}}), 1e-12));
  // A pentagram turns left everywhere but winds twice.
  std::vector<Eigen::Vector2d> star;
  for (int k = 0; k < 5; ++k)
    star.emplace_back(std::cos(4 * M_PI * k / 5), std::sin(4 * M_PI * k / 5));
  EXPECT_FALSE(is_convex_ccw(labelled_polygon(star), 1e-12));
  EXPECT_FALSE(is_convex_ccw(labelled_polygon({{0, 0}, {1, 0}, {NAN, 1}}), 1e-12));
  auto missing_label = square(0, 1);
  missing_label.side_labels.pop_back();
  EXPECT_FALSE(is_convex_ccw(missing_label, 1e-12));
  // Collinear vertices within the tolerance are fine.
  EXPECT_TRUE(is_convex_ccw(labelled_polygon({{0, 0}, {1, 0}, {2, 1e-15}, {2, 2}}), 1e-12));
}

}  // namespace
}  // namespace facetlab::forward
