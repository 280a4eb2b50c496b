#include "rig/rig.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <random>
#include <string>

#include "forward/scene_json.h"
#include "rig/rig_json.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::rig {
namespace {

std::string rig_path(const std::string& name) {
  return std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/" + name;
}

Rig plane_rig() {
  return read_rig_file(rig_path("lab_plane.json"));
}
Rig sphere_rig() {
  return read_rig_file(rig_path("lab_sphere.json"));
}

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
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

TEST(RigFilesTest, ShippedRigsReadWithTheirValues) {
  const Rig plane = plane_rig();
  EXPECT_EQ(plane.camera.width_px, 2000);
  EXPECT_EQ(plane.camera.height_px, 2000);
  EXPECT_EQ(plane.camera.k_matrix(0, 0), 1100.0);
  EXPECT_EQ(plane.camera.distortion.size(), 5u);
  EXPECT_EQ(plane.screen.kind, forward::Screen::Kind::kPlane);
  EXPECT_EQ(plane.screen.point_in_rig, Eigen::Vector3d(0, 0, 120));
  EXPECT_EQ(plane.screen.normal_in_rig, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(plane.screen.hole_radius_mm, 3.5);
  EXPECT_EQ(plane.laser.radius_mm, 3.0);
  EXPECT_EQ(plane.laser.wavelength_nm, 632.8);
  ASSERT_TRUE(plane.laser.stokes_w_per_mm2.has_value());
  const Rig sphere = sphere_rig();
  EXPECT_EQ(sphere.screen.kind, forward::Screen::Kind::kSphere);
  EXPECT_EQ(sphere.screen.radius_mm, 100.0);
  EXPECT_EQ(sphere.camera.distortion.size(), 8u);
  EXPECT_FALSE(sphere.laser.stokes_w_per_mm2.has_value());
}

// The optical axis is undistorted: the principal point's ray is the camera's z axis.
// Plane rig: from (0, -105, -20) along (0, 0.6, 0.8), z = 120 after 175 mm: (0, 0, 120).
// Sphere rig: from (0, -48, -64), |p + s d| = 100 gives s^2 - 160 s - 3600 = 0, s = 180:
// (0, 60, 80).
TEST(RigMapsTest, PrincipalPointMeetsTheScreenWhereGeometrySays) {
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

TEST(RigMapsTest, PixelToScreenToPixelRoundTripsAcrossThePlaneImage) {
  expect_pixel_round_trip(plane_rig());
}

TEST(RigMapsTest, PixelToScreenToPixelRoundTripsAcrossTheSphereImage) {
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

TEST(RigMapsTest, DirectionToScreenToDirectionRoundTripsForThePlane) {
  // z >= 0.1: up to 84 degrees off the axis, 1.2 m out on the plane.
  expect_direction_round_trip(plane_rig(), 0.1);
}

TEST(RigMapsTest, DirectionToScreenToDirectionRoundTripsForTheSphere) {
  expect_direction_round_trip(sphere_rig(), -1.0);  // every direction meets the sphere
}

TEST(RigMapsTest, SphereDirectionsLandAtTheRadius) {
  // The sphere is centred on the stone: direction d lands at 100 d.
  const Rig rig = sphere_rig();
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.4, 0.5).normalized();
  EXPECT_LE((*screen_point_from_direction(rig, d) - 100.0 * d).norm(), 1e-12);
}

TEST(RigMapsTest, MissesAreReportedNotInvented) {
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

TEST(RigMapsTest, LaserHoleIsOnTheAxis) {
  const Rig plane = plane_rig();
  EXPECT_TRUE(in_screen_hole(plane.screen, Eigen::Vector3d(0, 0, 120)));
  EXPECT_TRUE(in_screen_hole(plane.screen, Eigen::Vector3d(3.4, 0, 120)));
  EXPECT_FALSE(in_screen_hole(plane.screen, Eigen::Vector3d(0, 3.6, 120)));
  const Rig sphere = sphere_rig();
  EXPECT_TRUE(in_screen_hole(sphere.screen, Eigen::Vector3d(0, 0, 100)));
  EXPECT_FALSE(in_screen_hole(sphere.screen, Eigen::Vector3d(0, 60, 80)));
}

using Jet3 = ceres::Jet<double, 3>;

TEST(RigMapsTest, TemplatedProjectionIsTheDoubleOneBitForBit) {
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

TEST(RigMapsTest, JetDirectionToPixelHasTheValueAndDerivativesOfTheDoubleMap) {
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

TEST(RigSceneTest, SceneForRigIsAValidSceneWithTheLaserAndScreen) {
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

// ---- The file format ----

void expect_same_rig_bits(const Rig& a, const Rig& b) {
  EXPECT_EQ(a.camera.width_px, b.camera.width_px);
  EXPECT_EQ(a.camera.height_px, b.camera.height_px);
  for (int i = 0; i < 9; ++i) {
    EXPECT_TRUE(same_bits(a.camera.k_matrix.data()[i], b.camera.k_matrix.data()[i]));
    EXPECT_TRUE(same_bits(a.camera.rig_from_camera_rotation.data()[i],
                          b.camera.rig_from_camera_rotation.data()[i]));
    EXPECT_TRUE(same_bits(a.stone_pose.rig_from_stone_rotation.data()[i],
                          b.stone_pose.rig_from_stone_rotation.data()[i]));
  }
  ASSERT_EQ(a.camera.distortion.size(), b.camera.distortion.size());
  for (size_t i = 0; i < a.camera.distortion.size(); ++i) {
    EXPECT_TRUE(same_bits(a.camera.distortion[i], b.camera.distortion[i]));
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(same_bits(a.camera.rig_from_camera_translation_mm[i],
                          b.camera.rig_from_camera_translation_mm[i]));
    EXPECT_TRUE(same_bits(a.screen.point_in_rig[i], b.screen.point_in_rig[i]));
    EXPECT_TRUE(same_bits(a.screen.normal_in_rig[i], b.screen.normal_in_rig[i]));
    EXPECT_TRUE(same_bits(a.screen.center_in_rig[i], b.screen.center_in_rig[i]));
    EXPECT_TRUE(same_bits(a.laser.direction_in_rig[i], b.laser.direction_in_rig[i]));
    EXPECT_TRUE(same_bits(a.laser.through_in_rig[i], b.laser.through_in_rig[i]));
    EXPECT_TRUE(same_bits(a.stone_pose.rig_from_stone_translation_mm[i],
                          b.stone_pose.rig_from_stone_translation_mm[i]));
  }
  EXPECT_EQ(a.screen.kind, b.screen.kind);
  EXPECT_TRUE(same_bits(a.screen.radius_mm, b.screen.radius_mm));
  EXPECT_TRUE(same_bits(a.screen.hole_radius_mm, b.screen.hole_radius_mm));
  EXPECT_TRUE(same_bits(a.laser.radius_mm, b.laser.radius_mm));
  EXPECT_TRUE(same_bits(a.laser.wavelength_nm, b.laser.wavelength_nm));
  EXPECT_EQ(a.laser.stokes_w_per_mm2.has_value(), b.laser.stokes_w_per_mm2.has_value());
  EXPECT_EQ(a.laser.s_axis_in_rig.has_value(), b.laser.s_axis_in_rig.has_value());
}

TEST(RigJsonTest, RoundTripIsBitExact) {
  // Values that need all 17 digits, and a rotation that is orthonormal only to rounding.
  Rig rig = plane_rig();
  rig.camera.k_matrix(0, 0) = 1100.0 + 1.0 / 3.0;
  rig.camera.k_matrix(1, 2) = 1000.0 / 7.0;
  rig.camera.distortion = {-0.1 / 3, 0.02 / 7, 1e-17, -3e-5, 0.1, 0.2 / 3, -0.3 / 11, 1e-300};
  const double c = std::cos(0.3);
  const double s = std::sin(0.3);
  rig.stone_pose.rig_from_stone_rotation << c, -s, 0, s, c, 0, 0, 0, 1;
  rig.stone_pose.rig_from_stone_translation_mm = Eigen::Vector3d(0.1, -0.2, 1.0 / 3.0);
  rig.laser.through_in_rig = Eigen::Vector3d(0.1, 0.2, 30.0);
  const std::string text = dump_json(rig_to_json(rig));
  const Rig read = parse_rig_json(text, "written.json");
  expect_same_rig_bits(rig, read);
  EXPECT_EQ(dump_json(rig_to_json(read)), text);
  // Through a file, written atomically.
  const std::string path = ::testing::TempDir() + "/rig_round_trip.json";
  write_rig_file(path, rig);
  expect_same_rig_bits(rig, read_rig_file(path));
  for (const char* name : {"lab_plane.json", "lab_sphere.json"}) {
    const Rig shipped = read_rig_file(rig_path(name));
    expect_same_rig_bits(shipped, parse_rig_json(dump_json(rig_to_json(shipped)), name));
  }
}

TEST(RigJsonTest, CameraOnlyFilesHoldJustTheCamera) {
  const Rig rig = sphere_rig();
  const nlohmann::json document = camera_only_rig_json(rig.camera);
  const Camera camera = camera_from_rig_json(document, "cam.json");
  EXPECT_EQ(camera.k_matrix, rig.camera.k_matrix);
  EXPECT_EQ(camera.distortion, rig.camera.distortion);
  EXPECT_EQ(camera.rig_from_camera_translation_mm, rig.camera.rig_from_camera_translation_mm);
  try {
    rig_from_json(document, "cam.json");
    FAIL() << "a camera-only file is not a whole rig";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cam.json: /: missing key 'screen'");
  }
}

struct BadRig {
  const char* file;      // which shipped rig to start from
  const char* pointer;   // JSON pointer to change
  nlohmann::json value;  // new value; null removes the key
  const char* message;   // expected message after "bad.json: "
};

TEST(RigJsonTest, BadRigsFailWithTheFileAndPlace) {
  using nlohmann::json;
  const json k_lower = json::array(
      {json::array({1100, 0, 999.5}), json::array({0.5, 1100, 999.5}), json::array({0, 0, 1})});
  const json turned_away = json::array(
      {json::array({1, 0, 0}), json::array({0, -0.8, -0.6}), json::array({0, 0.6, -0.8})});
  const json reflection = json::array(
      {json::array({-1, 0, 0}), json::array({0, 0.8, 0.6}), json::array({0, -0.6, 0.8})});
  const std::vector<BadRig> cases = {
      {"lab_plane.json", "/camera/K", nullptr, "/camera: missing key 'K'"},
      {"lab_plane.json", "/laser", nullptr, "/: missing key 'laser'"},
      {"lab_plane.json", "/camera/rig_from_camera/t", nullptr,
       "/camera/rig_from_camera: missing key 't'"},
      {"lab_plane.json", "/screen/normal", nullptr, "/screen: missing key 'normal'"},
      {"lab_sphere.json", "/screen/radius_mm", nullptr, "/screen: missing key 'radius_mm'"},
      {"lab_plane.json", "/laser/wavelength_nm", nullptr, "/laser: missing key 'wavelength_nm'"},
      {"lab_plane.json", "/camera/K/0/2", json(std::nan("")),
       "/camera/K/0/2: expected a number, found null"},
      {"lab_plane.json", "/camera/K/0/2", json(INFINITY),
       "/camera/K/0/2: expected a number, found null"},
      {"lab_plane.json", "/camera/distortion/1", json("0.02"),
       "/camera/distortion/1: expected a number, found string"},
      {"lab_plane.json", "/camera/rig_from_camera/R/0/0", 1.1,
       "/camera/rig_from_camera/R: R is not a rotation (R^T R differs from I)"},
      {"lab_plane.json", "/camera/rig_from_camera/R", reflection,
       "/camera/rig_from_camera/R: R is a reflection (determinant -1), not a rotation"},
      {"lab_plane.json", "/camera/rig_from_camera/R/2", json::array({0, -0.6}),
       "/camera/rig_from_camera/R/2: expected 3 numbers [x, y, z]"},
      {"lab_plane.json", "/camera/K/0/0", -1100, "/camera/K/0/0: fx (K[0][0]) must be positive"},
      {"lab_plane.json", "/camera/K/1/1", 0, "/camera/K/1/1: fy (K[1][1]) must be positive"},
      {"lab_plane.json", "/camera/K/0/1", 0.5,
       "/camera/K/0/1: skew (K[0][1]) must be 0: OpenCV's camera model has none"},
      {"lab_plane.json", "/camera/K", k_lower,
       "/camera/K: K must be upper triangular [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]"},
      {"lab_plane.json", "/camera/K/2/2", 2, "/camera/K/2/2: K[2][2] must be 1"},
      {"lab_plane.json", "/camera/image_size/0", 0, "/camera/image_size/0: must be positive"},
      {"lab_plane.json", "/camera/image_size/1", -2000, "/camera/image_size/1: must be positive"},
      {"lab_plane.json", "/camera/image_size/1", 1999.5,
       "/camera/image_size/1: expected a whole number"},
      {"lab_plane.json", "/camera/image_size", json::array({2000}),
       "/camera/image_size: expected [width, height] in pixels"},
      {"lab_plane.json", "/camera/distortion", json::array({0.1, 0.2, 0, 0, 0, 0}),
       "/camera/distortion: expected 0, 4, 5, 8 or 12 coefficients [k1, k2, p1, p2, k3, k4, k5, "
       "k6, s1..s4], found 6"},
      {"lab_plane.json", "/camera/distortion",
       json::array({0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}),
       "/camera/distortion: the 14-coefficient tilted-sensor model is not supported (use 0, 4, 5, "
       "8 or 12)"},
      {"lab_plane.json", "/screen/type", "cylinder",
       "/screen/type: unknown screen type 'cylinder' (a rig's screen is plane or sphere)"},
      {"lab_plane.json", "/screen/type", "far",
       "/screen/type: unknown screen type 'far' (a rig's screen is plane or sphere)"},
      {"lab_plane.json", "/format", "facetlab.rig/2",
       "/format: expected \"facetlab.rig/1\", found \"facetlab.rig/2\""},
      {"lab_plane.json", "/camera/rig_from_camera/R", turned_away,
       "/camera/rig_from_camera: the camera does not see the screen: screen point [0, 0, 120] is "
       "behind it"},
      {"lab_plane.json", "/screen/point", json::array({0, 0, 0}),
       "/screen: the stone centre lies in the screen plane"},
      {"lab_plane.json", "/screen/point", json::array({0, 0, -20}),
       "/screen: the camera centre lies in the screen plane"},
      {"lab_plane.json", "/screen/normal", json::array({0, 0, 0}),
       "/screen/normal: direction has zero length"},
      {"lab_plane.json", "/screen/hole_radius_mm", -1, "/screen/hole_radius_mm: must be >= 0"},
      {"lab_sphere.json", "/screen/hole_radius_mm", 100,
       "/screen/hole_radius_mm: must be smaller than the sphere's radius_mm"},
      {"lab_sphere.json", "/screen/radius_mm", -100, "/screen/radius_mm: must be positive"},
      {"lab_sphere.json", "/screen/center", json::array({0, 0, 200}),
       "/screen: the stone centre must be inside the sphere"},
      {"lab_plane.json", "/laser/direction", json::array({0, 0, 1}),
       "/laser/direction: the laser must travel toward -z (the rig frame's +z points to the "
       "laser)"},
      {"lab_plane.json", "/laser/radius_mm", 0, "/laser/radius_mm: must be positive"},
      {"lab_plane.json", "/laser/wavelength_nm", 50,
       "/laser/wavelength_nm: must be in [200, 2000] nm"},
      {"lab_plane.json", "/laser/stokes", json::array({1, 2, 0, 0}),
       "/laser/stokes: degree of polarisation sqrt(S1^2+S2^2+S3^2)/S0 exceeds 1"},
      {"lab_plane.json", "/laser/s_axis", json::array({0, 0.6, 0.8}),
       "/laser/s_axis: must be perpendicular to the direction"},
      {"lab_plane.json", "/stone_pose/R/1/1", 0.5,
       "/stone_pose/R: R is not a rotation (R^T R differs from I)"},
      {"lab_plane.json", "/camera", json::array(), "/camera: expected an object, found array"},
  };
  for (const BadRig& bad : cases) {
    json document = parse_json_text(read_text_file(rig_path(bad.file)), bad.file);
    const json::json_pointer pointer(bad.pointer);
    if (bad.value.is_null() && std::string(bad.message).find("missing key") != std::string::npos) {
      document[pointer.parent_pointer()].erase(pointer.back());
    } else {
      document[pointer] = bad.value;
    }
    // Through the text, as a user's file would arrive (nlohmann writes NaN and inf as null).
    const std::string text = document.dump(2);
    try {
      parse_rig_json(text, "bad.json");
      ADD_FAILURE() << "accepted " << bad.pointer << " = " << bad.value.dump();
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message, std::string("bad.json: ") + bad.message);
      EXPECT_EQ(message.find('\n'), std::string::npos);
    }
  }
}

TEST(RigJsonTest, BrokenTextAndMissingFilesFailCleanly) {
  std::string text = read_text_file(rig_path("lab_plane.json"));
  text.replace(text.find("999.5"), 5, "NaN");
  auto message_of = [](auto&& action) -> std::string {
    try {
      action();
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string nan_message = message_of([&] { parse_rig_json(text, "nan.json"); });
  EXPECT_EQ(nan_message.rfind("nan.json: line 6, column ", 0), 0u) << nan_message;
  EXPECT_NE(nan_message.find("invalid JSON"), std::string::npos);
  EXPECT_EQ(message_of([] { parse_rig_json("", "empty.json"); }), "empty.json: file is empty");
  EXPECT_EQ(message_of([] { parse_rig_json("[1, 2]", "list.json"); }),
            "list.json: /: expected an object, found array");
  EXPECT_NE(
      message_of([] { read_rig_file("/nonexistent/rig.json"); }).find("/nonexistent/rig.json"),
      std::string::npos);
}

TEST(RigYamlTest, IntrinsicsReadBackInOpenCV) {
  for (const Rig& rig : {plane_rig(), sphere_rig()}) {
    Rig exact = rig;
    exact.camera.k_matrix(0, 2) = 1000.0 / 3.0;  // needs all 17 digits
    const std::string yaml = intrinsics_to_opencv_yaml(exact);
    cv::FileStorage storage(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    ASSERT_TRUE(storage.isOpened());
    cv::Mat camera_matrix;
    cv::Mat distortion;
    int width = 0;
    int height = 0;
    storage["camera_matrix"] >> camera_matrix;
    storage["distortion_coefficients"] >> distortion;
    storage["image_width"] >> width;
    storage["image_height"] >> height;
    EXPECT_EQ(width, 2000);
    EXPECT_EQ(height, 2000);
    ASSERT_EQ(camera_matrix.rows, 3);
    ASSERT_EQ(camera_matrix.cols, 3);
    ASSERT_EQ(camera_matrix.type(), CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        EXPECT_TRUE(same_bits(camera_matrix.at<double>(i, j), exact.camera.k_matrix(i, j)));
      }
    }
    ASSERT_EQ(distortion.total(), exact.camera.distortion.size());
    for (size_t i = 0; i < exact.camera.distortion.size(); ++i) {
      EXPECT_TRUE(
          same_bits(distortion.at<double>(static_cast<int>(i)), exact.camera.distortion[i]));
    }
  }
  // A camera without distortion gets OpenCV's five zeros.
  Camera plain = plane_rig().camera;
  plain.distortion.clear();
  cv::FileStorage storage(intrinsics_to_opencv_yaml(plain),
                          cv::FileStorage::READ | cv::FileStorage::MEMORY);
  cv::Mat distortion;
  storage["distortion_coefficients"] >> distortion;
  EXPECT_EQ(distortion.total(), 5u);
  EXPECT_EQ(cv::countNonZero(distortion), 0);
}

}  // namespace
}  // namespace facetlab::rig
