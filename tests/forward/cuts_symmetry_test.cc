#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <string>

#include "tests/forward/cut_test_support.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::cut;
using test::facet_named;
using test::tilt_from_up_deg;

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
    EXPECT_NEAR(std::remainder(std::atan2(n.y(), n.x()) / kRadPerDeg - 45.0 * k, 360.0), 0.0,
                1e-12);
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

}  // namespace
}  // namespace facetlab::forward
