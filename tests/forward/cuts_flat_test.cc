#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "tests/forward/cut_test_support.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::cut;
using test::expect_closed_solid;
using test::facet_named;
using test::geometry;
using test::tilt_from_up_deg;

// ---------------------------------------------------------------------------------------
// The flat plates and the prism: volumes and areas against closed forms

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

// ---------------------------------------------------------------------------------------
// Euler characteristic and non-redundancy over parameter sweeps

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

}  // namespace
}  // namespace facetlab::forward
