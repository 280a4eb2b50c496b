#include "rig/rig_json.h"

#include <Eigen/LU>
#include <cmath>
#include <opencv2/core.hpp>
#include <sstream>

#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::rig {
namespace {

using nlohmann::json;

// Rotation orthonormality and perpendicularity checks allow 1e-9: far above the rounding
// of 17-digit values, far below anything a user means (as the scene reader).
constexpr double kGeometryTolerance = 1e-9;
constexpr double kStokesTolerance = 1e-12;
constexpr int kMaxImageSidePx = 1'000'000;
constexpr double kMinWavelengthNm = 200.0;
constexpr double kMaxWavelengthNm = 2000.0;

std::string format_vector(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return out.str();
}

// A 3x3 matrix given as 3 rows of 3 numbers.
Eigen::Matrix3d matrix3_from_json(const JsonPlace& place) {
  place.require_array();
  if (place.size() != 3) place.fail("expected 3 rows of 3 numbers");
  Eigen::Matrix3d m;
  for (size_t i = 0; i < 3; ++i) m.row(i) = place[i].vector3().transpose();
  return m;
}

Eigen::Matrix3d rotation_from_json(const JsonPlace& place) {
  const Eigen::Matrix3d r = matrix3_from_json(place);
  const double off_orthonormal =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off_orthonormal > kGeometryTolerance)
    place.fail("R is not a rotation (R^T R differs from I)");
  if (r.determinant() < 0.0) place.fail("R is a reflection (determinant -1), not a rotation");
  return r;
}

int image_side_from_json(const JsonPlace& place) {
  const int side = place.integer();
  if (side <= 0) place.fail("must be positive");
  if (side > kMaxImageSidePx) place.fail("must be at most 1000000 pixels");
  return side;
}

Eigen::Matrix3d k_matrix_from_json(const JsonPlace& place) {
  const Eigen::Matrix3d k = matrix3_from_json(place);
  if (!(k(0, 0) > 0.0)) place[0][0].fail("fx (K[0][0]) must be positive");
  if (!(k(1, 1) > 0.0)) place[1][1].fail("fy (K[1][1]) must be positive");
  if (k(0, 1) != 0.0) place[0][1].fail("skew (K[0][1]) must be 0: OpenCV's camera model has none");
  if (k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0) {
    place.fail("K must be upper triangular [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  }
  if (k(2, 2) != 1.0) place[2][2].fail("K[2][2] must be 1");
  return k;
}

std::vector<double> distortion_from_json(const JsonPlace& place) {
  std::vector<double> distortion = place.numbers();
  if (distortion.size() == 14) {
    place.fail("the 14-coefficient tilted-sensor model is not supported (use 0, 4, 5, 8 or 12)");
  }
  if (!supported_distortion_count(distortion.size())) {
    place.fail(
        "expected 0, 4, 5, 8 or 12 coefficients [k1, k2, p1, p2, k3, k4, k5, k6, s1..s4], "
        "found " +
        std::to_string(distortion.size()));
  }
  return distortion;
}

Camera camera_from_place(const JsonPlace& place) {
  place.require_object();
  Camera camera;
  const JsonPlace size = place["image_size"];
  if (size.size() != 2) size.fail("expected [width, height] in pixels");
  camera.width_px = image_side_from_json(size[0]);
  camera.height_px = image_side_from_json(size[1]);
  camera.k_matrix = k_matrix_from_json(place["K"]);
  camera.distortion = distortion_from_json(place["distortion"]);
  const JsonPlace pose = place["rig_from_camera"];
  pose.require_object();
  camera.rig_from_camera_rotation = rotation_from_json(pose["R"]);
  camera.rig_from_camera_translation_mm = pose["t"].vector3();
  return camera;
}

forward::Screen screen_from_place(const JsonPlace& place) {
  place.require_object();
  forward::Screen screen;
  const std::string type = place["type"].string();
  if (type == "plane") {
    screen.kind = forward::Screen::Kind::kPlane;
    screen.point_in_rig = place["point"].vector3();
    screen.normal_in_rig = place["normal"].unit_vector3();
  } else if (type == "sphere") {
    screen.kind = forward::Screen::Kind::kSphere;
    screen.center_in_rig = place["center"].vector3();
    screen.radius_mm = place["radius_mm"].positive_number();
  } else {
    place["type"].fail("unknown screen type '" + type + "' (a rig's screen is plane or sphere)");
  }
  if (place.has("hole_radius_mm")) {
    const JsonPlace hole = place["hole_radius_mm"];
    screen.hole_radius_mm = hole.number();
    if (screen.hole_radius_mm < 0.0) hole.fail("must be >= 0");
    if (screen.kind == forward::Screen::Kind::kSphere &&
        screen.hole_radius_mm >= screen.radius_mm) {
      hole.fail("must be smaller than the sphere's radius_mm");
    }
  }
  return screen;
}

Eigen::Vector4d stokes_from_place(const JsonPlace& place) {
  place.require_array();
  if (place.size() != 4) place.fail("expected 4 numbers [S0, S1, S2, S3]");
  const Eigen::Vector4d s(place[0].number(), place[1].number(), place[2].number(),
                          place[3].number());
  if (!(s[0] > 0.0)) place[0].fail("S0 (irradiance, W/mm^2) must be positive");
  if (s.tail<3>().norm() > s[0] * (1.0 + kStokesTolerance)) {
    place.fail("degree of polarisation sqrt(S1^2+S2^2+S3^2)/S0 exceeds 1");
  }
  return s;
}

Laser laser_from_place(const JsonPlace& place) {
  place.require_object();
  Laser laser;
  laser.direction_in_rig = place["direction"].unit_vector3();
  if (!(laser.direction_in_rig.z() < 0.0)) {
    place["direction"].fail(
        "the laser must travel toward -z (the rig frame's +z points to the laser)");
  }
  laser.through_in_rig = place["through"].vector3();
  laser.radius_mm = place["radius_mm"].positive_number();
  laser.wavelength_nm = place["wavelength_nm"].number();
  if (laser.wavelength_nm < kMinWavelengthNm || laser.wavelength_nm > kMaxWavelengthNm) {
    place["wavelength_nm"].fail("must be in [200, 2000] nm");
  }
  if (place.has("stokes")) laser.stokes_w_per_mm2 = stokes_from_place(place["stokes"]);
  if (place.has("s_axis")) {
    const Eigen::Vector3d s_axis = place["s_axis"].unit_vector3();
    if (std::abs(s_axis.dot(laser.direction_in_rig)) > kGeometryTolerance) {
      place["s_axis"].fail("must be perpendicular to the direction");
    }
    laser.s_axis_in_rig = s_axis;
  }
  return laser;
}

forward::StonePose stone_pose_from_place(const JsonPlace& place) {
  place.require_object();
  forward::StonePose pose;
  pose.rig_from_stone_rotation = rotation_from_json(place["R"]);
  pose.rig_from_stone_translation_mm = place["t"].vector3();
  return pose;
}

// A point every screen has that the camera must see: a plane's `point`, a sphere's top
// (where the laser hole is).
Eigen::Vector3d screen_reference_point(const forward::Screen& screen) {
  if (screen.kind == forward::Screen::Kind::kPlane) return screen.point_in_rig;
  return screen.center_in_rig + Eigen::Vector3d(0, 0, screen.radius_mm);
}

// The checks that relate the parts: the camera sees the screen; directions from the stone
// centre meet the screen once.
void check_geometry(const Rig& rig, const JsonPlace& root) {
  const forward::Screen& screen = rig.screen;
  const Camera& camera = rig.camera;
  const Eigen::Vector3d reference = screen_reference_point(screen);
  const Eigen::Vector3d reference_in_camera = camera.rig_from_camera_rotation.transpose() *
                                              (reference - camera.rig_from_camera_translation_mm);
  if (!(reference_in_camera.z() > 0.0)) {
    root["camera"]["rig_from_camera"].fail("the camera does not see the screen: screen point " +
                                           format_vector(reference) + " is behind it");
  }
  const Eigen::Vector3d& stone = stone_center_in_rig(rig);
  if (screen.kind == forward::Screen::Kind::kPlane) {
    const double scale = 1.0 + screen.point_in_rig.norm();
    const double camera_height =
        (camera.rig_from_camera_translation_mm - screen.point_in_rig).dot(screen.normal_in_rig);
    if (std::abs(camera_height) <= kGeometryTolerance * scale) {
      root["screen"].fail("the camera centre lies in the screen plane");
    }
    if (std::abs((stone - screen.point_in_rig).dot(screen.normal_in_rig)) <=
        kGeometryTolerance * scale) {
      root["screen"].fail("the stone centre lies in the screen plane");
    }
  } else if (!((stone - screen.center_in_rig).norm() < screen.radius_mm)) {
    root["screen"].fail("the stone centre must be inside the sphere");
  }
}

JsonPlace checked_root(const json& document, const std::string& file) {
  const JsonPlace root(file, document);
  root.require_object();
  const std::string format = root["format"].string();
  if (format != kRigFormat) {
    root["format"].fail("expected \"" + std::string(kRigFormat) + "\", found \"" + format + "\"");
  }
  return root;
}

json matrix3_to_json(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return rows;
}

json screen_to_json(const forward::Screen& screen) {
  json out;
  if (screen.kind == forward::Screen::Kind::kSphere) {
    out = {{"type", "sphere"},
           {"center", to_json(screen.center_in_rig)},
           {"radius_mm", screen.radius_mm}};
  } else {
    out = {{"type", "plane"},
           {"point", to_json(screen.point_in_rig)},
           {"normal", to_json(screen.normal_in_rig)}};
  }
  out["hole_radius_mm"] = screen.hole_radius_mm;
  return out;
}

json laser_to_json(const Laser& laser) {
  json out = {{"direction", to_json(laser.direction_in_rig)},
              {"through", to_json(laser.through_in_rig)},
              {"radius_mm", laser.radius_mm},
              {"wavelength_nm", laser.wavelength_nm}};
  if (laser.stokes_w_per_mm2) {
    const Eigen::Vector4d& s = *laser.stokes_w_per_mm2;
    out["stokes"] = {s[0], s[1], s[2], s[3]};
  }
  if (laser.s_axis_in_rig) out["s_axis"] = to_json(*laser.s_axis_in_rig);
  return out;
}

}  // namespace

Rig rig_from_json(const json& document, const std::string& file) {
  const JsonPlace root = checked_root(document, file);
  Rig rig;
  rig.camera = camera_from_place(root["camera"]);
  rig.screen = screen_from_place(root["screen"]);
  rig.laser = laser_from_place(root["laser"]);
  if (root.has("stone_pose")) rig.stone_pose = stone_pose_from_place(root["stone_pose"]);
  check_geometry(rig, root);
  return rig;
}

Rig parse_rig_json(const std::string& text, const std::string& file) {
  return rig_from_json(parse_json_text(text, file), file);
}

Rig read_rig_file(const std::string& path) {
  return parse_rig_json(read_text_file(path), path);
}

Camera camera_from_rig_json(const json& document, const std::string& file) {
  return camera_from_place(checked_root(document, file)["camera"]);
}

Camera read_camera_file(const std::string& path) {
  return camera_from_rig_json(parse_json_text(read_text_file(path), path), path);
}

json camera_to_json(const Camera& camera) {
  return {{"image_size", {camera.width_px, camera.height_px}},
          {"K", matrix3_to_json(camera.k_matrix)},
          {"distortion", camera.distortion},
          {"rig_from_camera",
           {{"R", matrix3_to_json(camera.rig_from_camera_rotation)},
            {"t", to_json(camera.rig_from_camera_translation_mm)}}}};
}

json camera_only_rig_json(const Camera& camera) {
  return {{"format", kRigFormat}, {"camera", camera_to_json(camera)}};
}

json rig_to_json(const Rig& rig) {
  json document;
  document["format"] = kRigFormat;
  document["camera"] = camera_to_json(rig.camera);
  document["screen"] = screen_to_json(rig.screen);
  document["laser"] = laser_to_json(rig.laser);
  document["stone_pose"] = {{"R", matrix3_to_json(rig.stone_pose.rig_from_stone_rotation)},
                            {"t", to_json(rig.stone_pose.rig_from_stone_translation_mm)}};
  return document;
}

void write_rig_file(const std::string& path, const Rig& rig) {
  write_file_atomically(path, dump_json(rig_to_json(rig)));
}

std::string intrinsics_to_opencv_yaml(const Camera& camera) {
  cv::Mat camera_matrix(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) camera_matrix.at<double>(i, j) = camera.k_matrix(i, j);
  }
  std::vector<double> coefficients = camera.distortion;
  if (coefficients.empty()) coefficients.assign(5, 0.0);
  const cv::Mat distortion = cv::Mat(coefficients, true).reshape(1, 1);
  cv::FileStorage storage(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  storage << "image_width" << camera.width_px;
  storage << "image_height" << camera.height_px;
  storage << "camera_matrix" << camera_matrix;
  storage << "distortion_coefficients" << distortion;
  return storage.releaseAndGetString();
}

std::string intrinsics_to_opencv_yaml(const Rig& rig) {
  return intrinsics_to_opencv_yaml(rig.camera);
}

}  // namespace facetlab::rig
