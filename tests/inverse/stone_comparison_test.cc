#include "inverse/stone_comparison.h"

#include <gtest/gtest.h>

#include "inverse/gauge.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// A stone re-expressed in another frame (rotated and shifted, the pose compensating) is the
// same stone in the rig: zero difference (the gauge of inverse/gauge.h).
TEST(StoneComparison, AFrameChangeIsNoDifference) {
  const forward::Stone stone = testing::chaton_8mm();
  const rig::Rig rig = testing::lab_rig();
  const forward::StonePose pose = testing::tilted_pose(rig, 0.7, 20.0, Eigen::Vector3d(0.1, 0, 0));
  GaugeAlignment gauge;
  gauge.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  gauge.shift_mm = Eigen::Vector3d(0.2, -0.1, 0.05);
  const StoneDifference d =
      compare_in_rig(apply_gauge(gauge, stone), apply_gauge(gauge, pose), stone, pose);
  EXPECT_LT(d.worst_normal_deg, 1e-12);
  EXPECT_LT(d.worst_distance_mm, 1e-12);
  EXPECT_TRUE(d.unpaired.empty());
}

// One facet turned by a known angle and moved by a known distance shows exactly that.
TEST(StoneComparison, OneFacetOffByAKnownAmount) {
  const forward::Stone stone = testing::chaton_8mm();
  forward::Stone off = stone;
  const int crown = off.facet_index("crown_3");
  ASSERT_GE(crown, 0);
  const Eigen::Vector3d axis = off.facets[crown].normal_in_stone.cross(Eigen::Vector3d::UnitZ());
  off.facets[crown].normal_in_stone =
      Eigen::AngleAxisd(0.25 * kPi / 180.0, axis.normalized()) * off.facets[crown].normal_in_stone;
  off.facets[crown].distance_mm += 0.013;
  off.facets.pop_back();  // the last pavilion facet is missing from one side
  const StoneDifference d = compare_in_rig(off, {}, stone, {});
  EXPECT_NEAR(d.worst_normal_deg, 0.25, 1e-9);
  EXPECT_NEAR(d.worst_distance_mm, 0.013, 1e-12);
  ASSERT_EQ(d.unpaired.size(), 1u);
  EXPECT_EQ(d.unpaired[0], stone.facets.back().name);
  EXPECT_NEAR(d.rms_normal_deg, 0.25 / std::sqrt(16.0), 1e-9);
}

}  // namespace
}  // namespace facetlab::inverse
