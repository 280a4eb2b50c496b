// Tests of forward/optics/ray_plane.h: the crossing, parallel rays, the tolerance behind the
// origin, and the two plane forms agreeing.

#include "forward/optics/ray_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace facetlab::forward {
namespace {

using V3 = Vec3<double>;

TEST(RayPlane, CrossingOfAnObliqueRay) {
  // The plane z = 2 (normal +z, distance 2) from the origin along (0, 0.6, 0.8): s = 2.5.
  double s = -1.0;
  ASSERT_TRUE(ray_plane_parameter(V3(0, 0, 1), 2.0, V3(0, 0, 0), V3(0, 0.6, 0.8), &s));
  EXPECT_DOUBLE_EQ(s, 2.5);
  // The flipped normal describes the same plane.
  ASSERT_TRUE(ray_plane_parameter(V3(0, 0, -1), -2.0, V3(0, 0, 0), V3(0, 0.6, 0.8), &s));
  EXPECT_DOUBLE_EQ(s, 2.5);
}

TEST(RayPlane, TheTwoPlaneFormsAgree) {
  const V3 normal = V3(1, -2, 3).normalized(), point(0.3, 0.1, 2.0);
  const V3 origin(-1, 0.5, 0.2), direction = V3(0.2, -0.1, 1).normalized();
  double s_distance = 0.0, s_point = 0.0;
  ASSERT_TRUE(ray_plane_parameter(normal, normal.dot(point), origin, direction, &s_distance));
  ASSERT_TRUE(ray_plane_parameter_through_point(point, normal, origin, direction, &s_point));
  EXPECT_NEAR(s_distance, s_point, 1e-15);
  EXPECT_NEAR((origin + s_point * direction - point).dot(normal), 0.0, 1e-15);
}

TEST(RayPlane, ParallelRaysAndNotANumberMissTheirPlane) {
  double s = 7.0;
  EXPECT_FALSE(ray_plane_parameter(V3(0, 0, 1), 1.0, V3(0, 0, 0), V3(1, 0, 0), &s));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(ray_plane_parameter(V3(0, 0, 1), nan, V3(0, 0, 0), V3(0, 0, 1), &s));
  EXPECT_FALSE(ray_plane_parameter(nan, 1.0, &s));
  EXPECT_FALSE(ray_plane_parameter(1.0, nan, &s));
  EXPECT_EQ(s, 7.0);  // untouched
}

TEST(RayPlane, CrossingsBehindTheOriginBeyondTheToleranceMiss) {
  double s = 0.0;
  EXPECT_FALSE(ray_plane_parameter(V3(0, 0, 1), -1.0, V3(0, 0, 0), V3(0, 0, 1), &s));
  // An origin on the plane up to rounding still crosses it.
  ASSERT_TRUE(ray_plane_parameter(-0.5 * kRayPlaneBehindToleranceMm, 1.0, &s));
  EXPECT_EQ(s, -0.5 * kRayPlaneBehindToleranceMm);
  EXPECT_FALSE(ray_plane_parameter(-2.0 * kRayPlaneBehindToleranceMm, 1.0, &s));
  ASSERT_TRUE(ray_plane_parameter(0.0, -1.0, &s));
  EXPECT_EQ(s, 0.0);
}

}  // namespace
}  // namespace facetlab::forward
