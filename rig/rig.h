#pragma once

// The lab rig of thesis ch. 4.4 (Fig. 4.2, 4.5, 4.6): a laser lights the stone from above,
// the exit beams thrown back land on a screen (plane or hemisphere) with a hole for the
// laser, and a camera photographs the screen. Every downstream part maps between the
// camera's pixels, points on the screen and directions from the stone through this.
//
// Frames: rig frame (mm; origin at the nominal stone centre, +z toward the laser, so the
// laser travels along -z); camera frame (OpenCV: x right, y down, z forward, mm); pixels
// (OpenCV: the centre of the top-left pixel is (0, 0)).

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "forward/optics/ray_plane.h"
#include "forward/scene.h"
#include "rig/camera_model.h"

namespace facetlab::rig {

struct Camera {
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d k_matrix = Eigen::Matrix3d::Identity();  // [fx 0 cx; 0 fy cy; 0 0 1]
  std::vector<double> distortion;  // OpenCV order: k1 k2 p1 p2 k3 [k4 k5 k6 [s1 s2 s3 s4]]
  // x_in_rig = rig_from_camera_rotation * x_in_camera + rig_from_camera_translation_mm, so
  // the translation is the camera centre in the rig frame.
  Eigen::Matrix3d rig_from_camera_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rig_from_camera_translation_mm = Eigen::Vector3d::Zero();
};

struct Laser {
  Eigen::Vector3d direction_in_rig = -Eigen::Vector3d::UnitZ();  // unit, travel direction
  Eigen::Vector3d through_in_rig = Eigen::Vector3d::Zero();      // a point on the beam axis
  double radius_mm = 3.0;
  double wavelength_nm = 632.8;
  std::optional<Eigen::Vector4d> stokes_w_per_mm2;  // irradiance Stokes vector
  std::optional<Eigen::Vector3d> s_axis_in_rig;     // reference axis of S1 (see SceneBeam)
};

struct Rig {
  Camera camera;
  forward::Screen screen;  // kPlane or kSphere (a rig has a real screen)
  Laser laser;
  forward::StonePose stone_pose;  // nominal pose; its translation is the stone centre
};

inline PinholeCamera<double> pinhole_camera(const Camera& camera) {
  return pinhole_camera(camera.k_matrix, camera.distortion);
}

// The stone's nominal centre in the rig frame, where directions start.
inline const Eigen::Vector3d& stone_center_in_rig(const Rig& rig) {
  return rig.stone_pose.rig_from_stone_translation_mm;
}

// ---- Templated maps (T = double or ceres::Jet); rig values enter as constants. ----

// The first point where the ray origin + s direction (s ahead, forward/optics/ray_plane.h)
// meets the screen: the plane,
// or the nearer sphere crossing ahead (the far one from inside the sphere). False when the
// ray runs parallel to the plane or away from it, or misses the sphere.
template <typename T>
bool screen_point_from_ray(const forward::Screen& screen, const Vec3<T>& origin_in_rig,
                           const Vec3<T>& direction_in_rig, Vec3<T>* point_in_rig) {
  using std::sqrt;
  if (screen.kind == forward::Screen::Kind::kPlane) {
    T s;
    if (!forward::ray_plane_parameter_through_point<T>(screen.point_in_rig.cast<T>(),
                                                       screen.normal_in_rig.cast<T>(),
                                                       origin_in_rig, direction_in_rig, &s)) {
      return false;
    }
    *point_in_rig = origin_in_rig + s * direction_in_rig;
    return true;
  }
  if (screen.kind != forward::Screen::Kind::kSphere) return false;
  // |m + s d|^2 = R^2 with m = origin - centre: a s^2 + 2 b s + c = 0.
  const Vec3<T> m = origin_in_rig - screen.center_in_rig.cast<T>();
  const T a = direction_in_rig.squaredNorm();
  const T b = m.dot(direction_in_rig);
  const T c = m.squaredNorm() - screen.radius_mm * screen.radius_mm;
  const T discriminant = b * b - a * c;
  if (!(discriminant >= 0.0) || !(a > 0.0)) return false;
  const T root = sqrt(discriminant);
  // The roots (-b -+ root)/a; take the nearer one ahead of the origin.
  const T near = (-b - root) / a;
  const T far = (-b + root) / a;
  const T s = near > 0.0 ? near : far;
  if (!(s > 0.0)) return false;
  *point_in_rig = origin_in_rig + s * direction_in_rig;
  return true;
}

// A point in the rig frame (on the screen, or anywhere) -> pixel. False for a point not in
// front of the camera.
template <typename T>
bool pixel_from_screen_point(const Rig& rig, const Vec3<T>& point_in_rig, Vec2<T>* pixel) {
  const Eigen::Matrix<T, 3, 3> camera_from_rig =
      rig.camera.rig_from_camera_rotation.transpose().cast<T>();
  const Vec3<T> point_in_camera =
      camera_from_rig * (point_in_rig - rig.camera.rig_from_camera_translation_mm.cast<T>());
  return project_to_pixel(pinhole_camera(rig.camera).cast<T>(), point_in_camera, pixel);
}

// Pixel -> the camera ray in the rig frame (origin at the camera centre, unit direction).
template <typename T>
bool ray_from_pixel(const Rig& rig, const Vec2<T>& pixel, Vec3<T>* origin_in_rig,
                    Vec3<T>* direction_in_rig) {
  Vec3<T> ray_in_camera;
  if (!camera_ray_from_pixel(pinhole_camera(rig.camera).cast<T>(), pixel, &ray_in_camera)) {
    return false;
  }
  *origin_in_rig = rig.camera.rig_from_camera_translation_mm.cast<T>();
  *direction_in_rig = rig.camera.rig_from_camera_rotation.cast<T>() * ray_in_camera.normalized();
  return true;
}

template <typename T>
bool screen_point_from_pixel(const Rig& rig, const Vec2<T>& pixel, Vec3<T>* point_in_rig) {
  Vec3<T> origin;
  Vec3<T> direction;
  if (!ray_from_pixel(rig, pixel, &origin, &direction)) return false;
  return screen_point_from_ray(rig.screen, origin, direction, point_in_rig);
}

// Unit direction from the stone's nominal centre to the point. (A point at the centre has
// no direction; the result is then not finite, and the rig reader keeps screens away.)
template <typename T>
Vec3<T> direction_from_screen_point(const Rig& rig, const Vec3<T>& point_in_rig) {
  return (point_in_rig - stone_center_in_rig(rig).cast<T>()).normalized();
}

// Where the ray from the stone's nominal centre along the direction meets the screen.
template <typename T>
bool screen_point_from_direction(const Rig& rig, const Vec3<T>& direction_in_rig,
                                 Vec3<T>* point_in_rig) {
  return screen_point_from_ray(rig.screen, Vec3<T>(stone_center_in_rig(rig).cast<T>()),
                               direction_in_rig, point_in_rig);
}

template <typename T>
bool pixel_from_direction(const Rig& rig, const Vec3<T>& direction_in_rig, Vec2<T>* pixel) {
  Vec3<T> point;
  if (!screen_point_from_direction(rig, direction_in_rig, &point)) return false;
  return pixel_from_screen_point(rig, point, pixel);
}

template <typename T>
bool direction_from_pixel(const Rig& rig, const Vec2<T>& pixel, Vec3<T>* direction_in_rig) {
  Vec3<T> point;
  if (!screen_point_from_pixel(rig, pixel, &point)) return false;
  *direction_in_rig = direction_from_screen_point(rig, point);
  return true;
}

// ---- The same maps for double, std::nullopt where the template returns false. ----

std::optional<Eigen::Vector2d> pixel_from_screen_point(const Rig& rig,
                                                       const Eigen::Vector3d& point_in_rig);
std::optional<Eigen::Vector3d> screen_point_from_pixel(const Rig& rig,
                                                       const Eigen::Vector2d& pixel);
Eigen::Vector3d direction_from_screen_point(const Rig& rig, const Eigen::Vector3d& point_in_rig);
std::optional<Eigen::Vector3d> screen_point_from_direction(const Rig& rig,
                                                           const Eigen::Vector3d& direction_in_rig);
std::optional<Eigen::Vector2d> pixel_from_direction(const Rig& rig,
                                                    const Eigen::Vector3d& direction_in_rig);
std::optional<Eigen::Vector3d> direction_from_pixel(const Rig& rig, const Eigen::Vector2d& pixel);

// Whether the pixel lies on the image: [-0.5, w - 0.5) x [-0.5, h - 0.5) (pixel centres at
// whole numbers).
bool pixel_in_image(const Camera& camera, const Eigen::Vector2d& pixel);

// A scene for the forward tracer: one disc beam of the laser's radius along its direction
// through `through`, the rig's screen and nominal stone pose; default limits and model.
forward::Scene scene_for_rig(const Rig& rig);

}  // namespace facetlab::rig
