#include "rig/rig_json.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <string>

#include "rig/rig.h"
#include "tests/rig/rig_fixtures.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::rig {
namespace {

using testing::plane_rig;
using testing::rig_path;
using testing::same_bits;
using testing::sphere_rig;

TEST(RigFiles, ShippedRigsReadWithTheirValues) {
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

TEST(RigJson, RoundTripIsBitExact) {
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

TEST(RigJson, CameraOnlyFilesHoldJustTheCamera) {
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

TEST(RigJson, BadRigsFailWithTheFileAndPlace) {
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

TEST(RigJson, BrokenTextAndMissingFilesFailCleanly) {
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

TEST(RigYaml, IntrinsicsReadBackInOpenCV) {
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
