#include "vision/component_split.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "tests/vision/detector_planes_fixture.h"

namespace facetlab::vision {
namespace {

using testing::PlanesFixture;
using testing::point_gaussians;

bool holds(const std::vector<cv::Point>& region, cv::Point p) {
  return std::find(region.begin(), region.end(), p) != region.end();
}

// The split of the component of the pixels above 5 DN in a noise-free image (noise 1 DN).
struct Split {
  std::size_t pixel_count = 0;
  std::vector<std::vector<cv::Point>> regions;
  std::vector<double> saddle_fraction;
};

Split split_above_5_dn(cv::Size size, const std::vector<testing::PointGaussian>& spots) {
  PlanesFixture f(point_gaussians(size, spots), 1.0);
  const detail::Component c = f.component_above(5.0);
  Split out;
  out.pixel_count = c.pixels.size();
  out.regions = detail::split_component(f.planes, c.pixels, c.box, {}, &out.saddle_fraction);
  return out;
}

// Two equal spots 4 sigma apart in one component: two traces that share out every pixel,
// each holding its own peak, and the same saddle fraction (the dip is deep: about
// 2 exp(-2) of the peak before the smoothing).
TEST(ComponentSplit, TwoSpotsWithADeepDipSplit) {
  const Split split = split_above_5_dn({48, 40}, {{1000, 20, 20, 2.0}, {1000, 28, 20, 2.0}});
  const auto& regions = split.regions;
  const auto& saddle_fraction = split.saddle_fraction;
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions[0].size() + regions[1].size(), split.pixel_count);
  EXPECT_NE(holds(regions[0], {20, 20}), holds(regions[1], {20, 20}));
  EXPECT_NE(holds(regions[0], {28, 20}), holds(regions[1], {28, 20}));
  ASSERT_EQ(saddle_fraction.size(), 2u);
  EXPECT_NEAR(saddle_fraction[0], saddle_fraction[1], 1e-6);
  EXPECT_GT(saddle_fraction[0], 0.15);
  EXPECT_LT(saddle_fraction[0], 0.4);
}

// One spot: one trace of all the pixels, no saddle.
TEST(ComponentSplit, OneSpotStaysWhole) {
  const Split split = split_above_5_dn({40, 40}, {{1000, 20.3, 19.6, 2.0}});
  ASSERT_EQ(split.regions.size(), 1u);
  EXPECT_EQ(split.regions[0].size(), split.pixel_count);
  EXPECT_EQ(split.saddle_fraction, std::vector<double>{0.0});
}

// A second maximum whose dip is below split_fraction of its peak merges into the brighter
// trace: between two spots 1.9 sigma apart the pixels dent by a few tenths of a per cent.
TEST(ComponentSplit, ShallowDipMerges) {
  EXPECT_EQ(split_above_5_dn({48, 40}, {{1000, 20, 20, 2.0}, {1000, 23.8, 20, 2.0}}).regions.size(),
            1u);
}

}  // namespace
}  // namespace facetlab::vision
