#include "forward/screen_geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "util/math.h"

namespace facetlab::forward {
namespace {

using Eigen::Vector3d;

Screen tilted_plane(double tilt_deg) {
  Screen s;
  s.kind = Screen::Kind::kPlane;
  s.point_in_rig = Vector3d(0, 0, 100);
  s.normal_in_rig = Vector3d(std::sin(tilt_deg * kRadPerDeg), 0, std::cos(tilt_deg * kRadPerDeg));
  return s;
}

Screen sphere(double radius_mm) {
  Screen s;
  s.kind = Screen::Kind::kSphere;
  s.center_in_rig = Vector3d(1, -2, 3);
  s.radius_mm = radius_mm;
  return s;
}

TEST(ScreenGeometry, PlaneDistanceIsTheClosedForm) {
  const Screen s = tilted_plane(30);
  const Vector3d p(2, 1, 5), d = Vector3d(0.1, 0.2, 1).normalized();
  // t = n.(q - p) / n.d for the plane through q with normal n.
  const double expected = s.normal_in_rig.dot(s.point_in_rig - p) / s.normal_in_rig.dot(d);
  EXPECT_NEAR(screen_distance_mm(s, p, d), expected, 1e-12);
  EXPECT_NEAR(s.normal_in_rig.dot(p + expected * d - s.point_in_rig), 0.0, 1e-12);
  // A ray along the plane never meets it; a ray away from it meets it behind (t < 0).
  const Vector3d along = s.normal_in_rig.cross(Vector3d::UnitY()).normalized();
  EXPECT_LT(screen_distance_mm(s, p, along), 0.0);
  EXPECT_LT(screen_distance_mm(s, p, -d), 0.0);
}

TEST(ScreenGeometry, SphereIsMetFromInsideAtItsRadius) {
  const Screen s = sphere(80);
  const Vector3d p(2, 0, 4), d = Vector3d(-0.3, 0.5, 0.8).normalized();
  const double t = screen_distance_mm(s, p, d);
  EXPECT_GT(t, 0.0);
  EXPECT_NEAR((p + t * d - s.center_in_rig).norm(), 80.0, 1e-10);
  // The normal there is the radius direction.
  const Vector3d n = screen_normal_at(s, p + t * d);
  EXPECT_NEAR(n.dot((p + t * d - s.center_in_rig) / 80.0), 1.0, 1e-12);
  Screen far;
  EXPECT_LT(screen_distance_mm(far, p, d), 0.0);
}

TEST(ScreenGeometry, HoleCentreIsWhereTheLaserAxisMeetsTheScreen) {
  const Screen plane = tilted_plane(20);
  // On the z axis: z = n.q / n_z.
  const auto centre = screen_hole_center_in_rig(plane);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 0.0, 0.0);
  EXPECT_NEAR(plane.normal_in_rig.dot(*centre - plane.point_in_rig), 0.0, 1e-12);
  EXPECT_FALSE(screen_hole_center_in_rig(tilted_plane(90)));  // parallel to the axis
  const Screen s = sphere(50);
  EXPECT_NEAR((*screen_hole_center_in_rig(s) - s.center_in_rig - Vector3d(0, 0, 50)).norm(), 0.0,
              0.0);
  Screen holed = plane;
  holed.hole_radius_mm = 2;
  EXPECT_TRUE(in_screen_hole(holed, *centre + Vector3d(0, 1.9, 0)));
  EXPECT_FALSE(in_screen_hole(holed, *centre + Vector3d(0, 2.1, 0)));
  EXPECT_FALSE(in_screen_hole(plane, *centre));  // no hole
}

// A square beam of side 1 mm, tilted by theta to a plane screen: its footprint is 1/cos(theta)
// mm^2 (the cross-section stretched along the tilt), so the irradiance is flux cos(theta).
TEST(ScreenGeometry, TraceFootprintIsTheCrossSectionOverTheCosine) {
  const Screen s = tilted_plane(0);
  const double theta = 35 * kRadPerDeg;
  ExitBeam exit;
  exit.direction_in_rig = Vector3d(std::sin(theta), 0, std::cos(theta));
  const Vector3d u = Vector3d::UnitY(), w = exit.direction_in_rig.cross(u);
  for (const auto& [a, b] : {std::pair{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}})
    exit.cross_section_in_rig.push_back(a * u + b * w);
  exit.centroid_in_rig = Vector3d::Zero();
  exit.area_mm2 = 1.0;
  exit.flux_w = 2.0;
  const auto trace = trace_on_screen(s, exit);
  ASSERT_TRUE(trace);
  EXPECT_NEAR(trace->area_mm2, 1.0 / std::cos(theta), 1e-12);
  EXPECT_NEAR(trace->irradiance_w_per_mm2, 2.0 * std::cos(theta), 1e-12);
  // The polygon's own area on the screen (shoelace in x, y) agrees.
  double twice_area = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector3d& p = trace->polygon_in_rig[i];
    const Vector3d& q = trace->polygon_in_rig[(i + 1) % 4];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  EXPECT_NEAR(std::abs(twice_area) / 2, 1.0 / std::cos(theta), 1e-12);
  // Its centroid in the laser hole: no trace.
  Screen holed = s;
  holed.hole_radius_mm = 200;
  EXPECT_FALSE(trace_on_screen(holed, exit));
}

}  // namespace
}  // namespace facetlab::forward
