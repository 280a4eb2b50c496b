#include "inverse/facet_tiers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "inverse/cut_model.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// A chaton has three tiers: the table, eight crown facets at the crown angle and eight
// pavilion facets at the pavilion angle; a tier angle a makes each of its facets steeper by
// exactly a (the normal turns by a away from the z axis).
TEST(FacetTiers, ChatonTiersAndTheirSlopeChange) {
  const forward::Stone cad = testing::chaton_8mm();
  const FacetTiers tiers = facet_tiers(cad);
  EXPECT_EQ(tiers.tiers, 3);
  const int crown = tiers.tier_of_facet[cad.facet_index("crown_1")];
  for (int k = 2; k <= 8; ++k)
    EXPECT_EQ(tiers.tier_of_facet[cad.facet_index("crown_" + std::to_string(k))], crown);
  // The tier model (inverse/cut_model.h) turns them: its crown slope value in degrees.
  const CutModel model = tier_model_of(cad, ReconstructOptions{});
  std::vector<double> values = model.cad_values;
  const auto slope =
      std::find(model.names.begin(), model.names.end(), "crown_40.00deg.slope_dev_deg");
  ASSERT_NE(slope, model.names.end());
  values[slope - model.names.begin()] = 0.01 * 180.0 / kPi;
  const std::vector<forward::Plane<double>> planes = model.planes(values);
  for (int k = 1; k <= 8; ++k) {
    const int i = cad.facet_index("crown_" + std::to_string(k));
    const double before = std::acos(cad.facets[i].normal_in_stone.normalized().z());
    EXPECT_NEAR(std::acos(planes[i].normal.z()) - before, 0.01, 1e-12);
    EXPECT_NEAR(planes[i].normal.norm(), 1.0, 1e-15);
    EXPECT_EQ(planes[i].distance_mm, cad.facets[i].distance_mm);
  }
  const int pavilion = cad.facet_index("pavilion_1");
  EXPECT_NEAR((planes[pavilion].normal - cad.facets[pavilion].normal_in_stone).norm(), 0.0, 1e-15);
}

// A brilliant's crown holds three tiers (star, bezel, upper girdle) within one group.
TEST(FacetTiers, BrilliantTiersFollowTheCadSlopes) {
  const forward::Stone cad = forward::make_cut("round_brilliant", {{"girdle_diameter_mm", 8.0}},
                                               *forward::named_material("cubic_zirconia"));
  const FacetTiers tiers = facet_tiers(cad);
  // Every facet of a tier has the same CAD slope.
  for (std::size_t i = 0; i < cad.facets.size(); ++i) {
    for (std::size_t j = 0; j < cad.facets.size(); ++j) {
      if (tiers.tier_of_facet[i] != tiers.tier_of_facet[j]) continue;
      EXPECT_NEAR(std::abs(tiers.cad_normal[i].z()), std::abs(tiers.cad_normal[j].z()), 1e-4);
    }
  }
  EXPECT_GE(tiers.tiers, 6);  // table, star, bezel, upper girdle, pavilion main, lower girdle
}

}  // namespace
}  // namespace facetlab::inverse
