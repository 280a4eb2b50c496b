// Proportions measured from the solid against the closed forms of the cuts that made it.
#include "forward/proportions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "forward/cuts.h"
#include "forward/gemcad_asc.h"
#include "forward/stone_geometry.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

Proportions measure(const Stone& stone) {
  return measure_proportions(stone, compute_geometry(stone.facets, "test"), "test");
}

struct Brilliant {
  double crown_deg, pavilion_deg, table_pct, girdle_pct;
};

// A round brilliant's bezel runs from the table corner (radius t R on the bezel axis) down to
// the girdle's main point (radius R) at the crown angle c, so crown height = (1 - t) R tan c;
// the pavilion mains run from the girdle's lower main point to the pointed culet on the axis
// at the pavilion angle p: pavilion depth = R tan p. With D = 2 R, in per cent of D:
//   crown height % = 50 (1 - t) tan c,  pavilion depth % = 50 tan p.
class BrilliantProportions : public ::testing::TestWithParam<Brilliant> {};

TEST_P(BrilliantProportions, MatchTheClosedForm) {
  const Brilliant b = GetParam();
  const Stone stone = make_cut("round_brilliant",
                               {{"girdle_diameter_mm", 6.5},
                                {"crown_angle_deg", b.crown_deg},
                                {"pavilion_angle_deg", b.pavilion_deg},
                                {"table_pct", b.table_pct},
                                {"girdle_thickness_pct", b.girdle_pct}},
                               *named_material("crown_glass"));
  const Proportions p = measure(stone);
  const double crown_pct = 50.0 * (1.0 - b.table_pct / 100.0) * std::tan(b.crown_deg * kRadPerDeg);
  const double pavilion_pct = 50.0 * std::tan(b.pavilion_deg * kRadPerDeg);
  EXPECT_NEAR(p.girdle_diameter_mm, 6.5, 1e-9);
  EXPECT_NEAR(p.crown_angle_deg, b.crown_deg, 1e-9);
  EXPECT_NEAR(p.pavilion_angle_deg, b.pavilion_deg, 1e-9);
  EXPECT_NEAR(p.table_pct, b.table_pct, 1e-9);
  EXPECT_NEAR(p.crown_height_pct, crown_pct, 1e-9);
  EXPECT_NEAR(p.girdle_pct, b.girdle_pct, 1e-9);
  EXPECT_NEAR(p.pavilion_depth_pct, pavilion_pct, 1e-9);
  EXPECT_NEAR(p.total_depth_pct, crown_pct + b.girdle_pct + pavilion_pct, 1e-9);
  EXPECT_EQ(p.crown_mains.size(), 8u);  // the bezels
  EXPECT_EQ(p.pavilion_mains.size(), 8u);
  for (const std::string& name : p.crown_mains) EXPECT_EQ(name.rfind("bezel", 0), 0u) << name;
  for (const std::string& name : p.pavilion_mains) EXPECT_EQ(name.rfind("pavilion", 0), 0u) << name;
}

INSTANTIATE_TEST_SUITE_P(Cuts, BrilliantProportions,
                         ::testing::Values(Brilliant{34.5, 40.75, 57.0, 0.0},
                                           Brilliant{34.5, 40.75, 57.0, 3.0},
                                           Brilliant{31.0, 42.0, 53.0, 2.0},
                                           Brilliant{36.0, 39.5, 62.0, 4.5}));

// The trichecker has no table: its crown ends in a point of six 10 deg facets (tier C), so
// no crown facet runs from the girdle to the top, and the crown angle is that of the largest
// crown tier along the girdle: the six 25 deg heptagons (tier B), each larger than a 29.73 deg
// triangle (tier A) between them. The 41 deg pavilion mains meet at the culet. Both points lie
// on the axis, at d_C / cos 10 deg above and d_P / cos 41 deg below the origin.
TEST(Proportions, TricheckerAnglesAreItsMainTiers) {
  std::ifstream in(std::string(FACETLAB_SOURCE_DIR) + "/testdata/trichecker12.asc",
                   std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const Stone stone = parse_gemcad_asc(bytes.str(), "trichecker12.asc", AscOptions{});
  const StoneGeometry geometry = compute_geometry(stone.facets, "test");
  const Proportions p = measure_proportions(stone, geometry, "test");
  EXPECT_NEAR(p.crown_angle_deg, 25.0, 1e-9);
  EXPECT_NEAR(p.pavilion_angle_deg, 41.0, 1e-9);
  EXPECT_EQ(p.crown_mains.size(), 6u);
  EXPECT_EQ(p.pavilion_mains.size(), 12u);
  EXPECT_GT(geometry.facet_area_mm2[stone.facet_index("B")],
            geometry.facet_area_mm2[stone.facet_index("A")]);
  EXPECT_EQ(p.table_pct, 0.0);
  EXPECT_GT(p.girdle_pct, 0.0);
  const double apex_mm =
      stone.facets[stone.facet_index("C")].distance_mm / std::cos(10 * kRadPerDeg);
  const double culet_mm =
      stone.facets[stone.facet_index("1")].distance_mm / std::cos(41 * kRadPerDeg);
  EXPECT_NEAR(p.total_depth_pct, 100.0 * (apex_mm + culet_mm) / p.girdle_diameter_mm, 1e-9);
  EXPECT_NEAR(p.total_depth_pct, p.crown_height_pct + p.girdle_pct + p.pavilion_depth_pct, 1e-9);
}

TEST(Proportions, APrismHasNoCrownAndPavilion) {
  const Stone stone = make_cut("prism", {}, *named_material("crown_glass"));
  EXPECT_THROW(measure(stone), InputError);
}

}  // namespace
}  // namespace facetlab::forward
