#include "rig/rig.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "forward/scene_json.h"
#include "forward/screen_geometry.h"
#include "tests/rig/rig_fixtures.h"

namespace facetlab::rig {
namespace {

using testing::plane_rig;
using testing::same_bits;
using testing::sphere_rig;

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Pixels over the whole image: a 41 x 41 grid from the corner pixel centres (0, 0) to
// (w-1, h-1), the image's outer corners (-0.5, -0.5) and (w-0.5, h-0.5), and random ones.
std::vector<Eigen::Vector2d> image_pixels(const Camera& camera) {
  std::vector<Eigen::Vector2d> pixels;
  for (int i = 0; i <= 40; ++i) {
    for (int j = 0; j <= 40; ++j) {
      pixels.emplace_back((camera.width_px - 1) * i / 40.0, (camera.height_px - 1) * j / 40.0);
    }
  }
  pixels.emplace_back(-0.5, -0.5);
  pixels.emplace_back(camera.width_px - 0.5, camera.height_px - 0.5);
  std::mt19937_64 random(23);
  std::uniform_real_distribution<double> u(-0.5, camera.width_px - 0.5);
  std::uniform_real_distribution<double> v(-0.5, camera.height_px - 0.5);
  for (int i = 0; i < 2000; ++i) pixels.emplace_back(u(random), v(random));
  return pixels;
}

// The optical axis is undistorted: the principal point's ray is the camera's z axis.
// Plane rig: from (0, -105, -20) along (0, 0.6, 0.8), z = 120 after 175 mm: (0, 0, 120).
// Sphere rig: from (0, -48, -64), |p + s d| = 100 gives s^2 - 160 s - 3600 = 0, s = 180:
// (0, 60, 80).
TEST(RigMaps, PrincipalPointMeetsTheScreenWhereGeometrySays) {
  const std::optional<Eigen::Vector3d> plane_hit =
      screen_point_from_pixel(plane_rig(), Eigen::Vector2d(999.5, 999.5));
  ASSERT_TRUE(plane_hit);
  EXPECT_LE((*plane_hit - Eigen::Vector3d(0, 0, 120)).norm(), 1e-9);
  const std::optional<Eigen::Vector3d> sphere_hit =
      screen_point_from_pixel(sphere_rig(), Eigen::Vector2d(999.5, 999.5));
  ASSERT_TRUE(sphere_hit);
  EXPECT_LE((*sphere_hit - Eigen::Vector3d(0, 60, 80)).norm(), 1e-9);
  // And back: the screen points project to the principal point.
  EXPECT_LE((*pixel_from_screen_point(plane_rig(), Eigen::Vector3d(0, 0, 120)) -
             Eigen::Vector2d(999.5, 999.5))
                .norm(),
            1e-9);
  EXPECT_LE((*pixel_from_screen_point(sphere_rig(), Eigen::Vector3d(0, 60, 80)) -
             Eigen::Vector2d(999.5, 999.5))
                .norm(),
            1e-9);
}

void expect_pixel_round_trip(const Rig& rig) {
  double worst_px = 0.0;
  double worst_off_screen_mm = 0.0;
  for (const Eigen::Vector2d& pixel : image_pixels(rig.camera)) {
    const std::optional<Eigen::Vector3d> point = screen_point_from_pixel(rig, pixel);
    ASSERT_TRUE(point) << pixel.transpose();
    const double off_screen_mm =
        rig.screen.kind == forward::Screen::Kind::kPlane
            ? std::abs((*point - rig.screen.point_in_rig).dot(rig.screen.normal_in_rig))
            : std::abs((*point - rig.screen.center_in_rig).norm() - rig.screen.radius_mm);
    worst_off_screen_mm =
        std::max(worst_off_screen_mm, off_screen_mm / (1.0 + point->norm() / 1000));
    const std::optional<Eigen::Vector2d> back = pixel_from_screen_point(rig, *point);
    ASSERT_TRUE(back);
    worst_px = std::max(worst_px, (*back - pixel).norm());
  }
  EXPECT_LE(worst_px, 1e-9);
  EXPECT_LE(worst_off_screen_mm, 1e-9);
}

TEST(RigMaps, PixelToScreenToPixelRoundTripsAcrossThePlaneImage) {
  expect_pixel_round_trip(plane_rig());
}

TEST(RigMaps, PixelToScreenToPixelRoundTripsAcrossTheSphereImage) {
  expect_pixel_round_trip(sphere_rig());
}

// Random unit directions with z >= min_z.
std::vector<Eigen::Vector3d> directions(double min_z) {
  std::mt19937_64 random(29);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Vector3d> out;
  while (out.size() < 3000) {
    const Eigen::Vector3d d =
        Eigen::Vector3d(normal(random), normal(random), normal(random)).normalized();
    if (d.z() >= min_z) out.push_back(d);
  }
  out.push_back(Eigen::Vector3d::UnitZ());  // the axis, through the hole
  return out;
}

void expect_direction_round_trip(const Rig& rig, double min_z) {
  double worst_screen_rad = 0.0;
  double worst_pixel_rad = 0.0;
  int through_image = 0;
  for (const Eigen::Vector3d& d : directions(min_z)) {
    const std::optional<Eigen::Vector3d> point = screen_point_from_direction(rig, d);
    ASSERT_TRUE(point) << d.transpose();
    worst_screen_rad =
        std::max(worst_screen_rad, angle_rad(direction_from_screen_point(rig, *point), d));
    // Through the photo, for the directions the camera sees.
    const std::optional<Eigen::Vector2d> pixel = pixel_from_direction(rig, d);
    if (!pixel || !pixel_in_image(rig.camera, *pixel)) continue;
    ++through_image;
    const std::optional<Eigen::Vector3d> back = direction_from_pixel(rig, *pixel);
    ASSERT_TRUE(back);
    worst_pixel_rad = std::max(worst_pixel_rad, angle_rad(*back, d));
  }
  EXPECT_LE(worst_screen_rad, 1e-9);
  EXPECT_LE(worst_pixel_rad, 1e-9);
  EXPECT_GT(through_image, 300);  // the test covers a good part of the image
}

TEST(RigMaps, DirectionToScreenToDirectionRoundTripsForThePlane) {
  // z >= 0.1: up to 84 degrees off the axis, 1.2 m out on the plane.
  expect_direction_round_trip(plane_rig(), 0.1);
}

TEST(RigMaps, DirectionToScreenToDirectionRoundTripsForTheSphere) {
  expect_direction_round_trip(sphere_rig(), -1.0);  // every direction meets the sphere
}

TEST(RigMaps, SphereDirectionsLandAtTheRadius) {
  // The sphere is centred on the stone: direction d lands at 100 d.
  const Rig rig = sphere_rig();
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.4, 0.5).normalized();
  EXPECT_LE((*screen_point_from_direction(rig, d) - 100.0 * d).norm(), 1e-12);
}

TEST(RigMaps, MissesAreReportedNotInvented) {
  const Rig plane = plane_rig();
  EXPECT_FALSE(screen_point_from_direction(plane, Eigen::Vector3d(0, 0, -1)));   // away
  EXPECT_FALSE(screen_point_from_direction(plane, Eigen::Vector3d(1, 0, 0)));    // parallel
  EXPECT_FALSE(pixel_from_screen_point(plane, Eigen::Vector3d(0, -200, -100)));  // behind camera
  // A ray from outside a sphere takes the near crossing: from (0, 0, -300) along +z the
  // sphere of radius 100 at the origin is met at z = -100; pointing away it is missed.
  const Rig sphere = sphere_rig();
  Eigen::Vector3d hit;
  ASSERT_TRUE(screen_point_from_ray<double>(sphere.screen, Eigen::Vector3d(0, 0, -300),
                                            Eigen::Vector3d(0, 0, 1), &hit));
  EXPECT_LE((hit - Eigen::Vector3d(0, 0, -100)).norm(), 1e-12);
  EXPECT_FALSE(screen_point_from_ray<double>(sphere.screen, Eigen::Vector3d(0, 0, -300),
                                             Eigen::Vector3d(0, 0, -1), &hit));
  EXPECT_FALSE(screen_point_from_ray<double>(sphere.screen, Eigen::Vector3d(0, 0, -300),
                                             Eigen::Vector3d(1, 0, 0), &hit));
}

TEST(RigMaps, LaserHoleIsOnTheAxis) {
  const Rig plane = plane_rig();
  EXPECT_TRUE(forward::in_screen_hole(plane.screen, Eigen::Vector3d(0, 0, 120)));
  EXPECT_TRUE(forward::in_screen_hole(plane.screen, Eigen::Vector3d(3.4, 0, 120)));
  EXPECT_FALSE(forward::in_screen_hole(plane.screen, Eigen::Vector3d(0, 3.6, 120)));
  const Rig sphere = sphere_rig();
  EXPECT_TRUE(forward::in_screen_hole(sphere.screen, Eigen::Vector3d(0, 0, 100)));
  EXPECT_FALSE(forward::in_screen_hole(sphere.screen, Eigen::Vector3d(0, 60, 80)));
}

using Jet3 = ceres::Jet<double, 3>;

TEST(RigMaps, TemplatedProjectionIsTheDoubleOneBitForBit) {
  for (const Rig& rig : {plane_rig(), sphere_rig()}) {
    int in_image = 0;
    for (const Eigen::Vector3d& d : directions(0.3)) {
      const std::optional<Eigen::Vector3d> point = screen_point_from_direction(rig, d);
      ASSERT_TRUE(point);
      const std::optional<Eigen::Vector2d> pixel = pixel_from_screen_point(rig, *point);
      if (!pixel || !pixel_in_image(rig.camera, *pixel)) continue;
      ++in_image;
      Eigen::Vector2d templated;
      ASSERT_TRUE(pixel_from_screen_point<double>(rig, *point, &templated));
      Vec3<Jet3> point_jet;
      for (int a = 0; a < 3; ++a) point_jet[a] = Jet3((*point)[a], a);
      Vec2<Jet3> jet;
      ASSERT_TRUE(pixel_from_screen_point(rig, point_jet, &jet));
      for (int a = 0; a < 2; ++a) {
        EXPECT_TRUE(same_bits(templated[a], (*pixel)[a]));
        EXPECT_TRUE(same_bits(jet[a].a, (*pixel)[a]));
      }
      // Derivatives against central differences (h = 1e-3 mm, screen points >= 100 mm
      // from the camera: relative truncation error ~(h / 100 mm)^2, rounding ~1e-13 / h).
      const double h = 1e-3;
      for (int a = 0; a < 3; ++a) {
        const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(a);
        const Eigen::Vector2d difference =
            (*pixel_from_screen_point(rig, Eigen::Vector3d(*point + step)) -
             *pixel_from_screen_point(rig, Eigen::Vector3d(*point - step))) /
            (2 * h);
        EXPECT_NEAR(jet.x().v[a], difference.x(), 1e-6 * (1 + std::abs(difference.x())));
        EXPECT_NEAR(jet.y().v[a], difference.y(), 1e-6 * (1 + std::abs(difference.y())));
      }
    }
    EXPECT_GT(in_image, 300);
  }
}

TEST(RigMaps, JetDirectionToPixelHasTheValueAndDerivativesOfTheDoubleMap) {
  // What the fit differentiates: exit direction -> pixel.
  const Rig rig = plane_rig();
  const Eigen::Vector3d d = Eigen::Vector3d(0.1, 0.25, 1).normalized();
  Vec3<Jet3> d_jet;
  for (int a = 0; a < 3; ++a) d_jet[a] = Jet3(d[a], a);
  Vec2<Jet3> pixel_jet;
  ASSERT_TRUE(pixel_from_direction(rig, d_jet, &pixel_jet));
  const Eigen::Vector2d pixel = *pixel_from_direction(rig, d);
  EXPECT_TRUE(same_bits(pixel_jet.x().a, pixel.x()));
  EXPECT_TRUE(same_bits(pixel_jet.y().a, pixel.y()));
  const double h = 1e-6;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(a);
    const Eigen::Vector2d difference = (*pixel_from_direction(rig, Eigen::Vector3d(d + step)) -
                                        *pixel_from_direction(rig, Eigen::Vector3d(d - step))) /
                                       (2 * h);
    EXPECT_NEAR(pixel_jet.x().v[a], difference.x(), 1e-3 * (1 + std::abs(difference.x())));
    EXPECT_NEAR(pixel_jet.y().v[a], difference.y(), 1e-3 * (1 + std::abs(difference.y())));
  }
}

TEST(RigScene, SceneForRigIsAValidSceneWithTheLaserAndScreen) {
  const Rig rig = plane_rig();
  const forward::Scene scene = scene_for_rig(rig);
  ASSERT_EQ(scene.beams.size(), 1u);
  EXPECT_EQ(scene.beams[0].direction_in_rig, rig.laser.direction_in_rig);
  EXPECT_EQ(scene.beams[0].center_in_rig, rig.laser.through_in_rig);
  EXPECT_EQ(scene.beams[0].radius_mm, 3.0);
  EXPECT_EQ(scene.beams[0].wavelength_nm, 632.8);
  EXPECT_EQ(scene.beams[0].stokes_w_per_mm2, *rig.laser.stokes_w_per_mm2);
  EXPECT_EQ(scene.screen.kind, forward::Screen::Kind::kPlane);
  EXPECT_EQ(scene.screen.point_in_rig, rig.screen.point_in_rig);
  EXPECT_EQ(scene.screen.hole_radius_mm, 3.5);
  // The scene reader (with its own validation) accepts it unchanged.
  const forward::Scene read = forward::scene_from_json(forward::scene_to_json(scene), "scene");
  EXPECT_EQ(forward::scene_to_json(read), forward::scene_to_json(scene));
  const forward::Scene sphere_scene = scene_for_rig(sphere_rig());
  EXPECT_EQ(sphere_scene.screen.kind, forward::Screen::Kind::kSphere);
  EXPECT_EQ(sphere_scene.beams[0].stokes_w_per_mm2, Eigen::Vector4d(1, 0, 0, 0));
}

}  // namespace
}  // namespace facetlab::rig
