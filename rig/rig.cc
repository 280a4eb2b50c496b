#include "rig/rig.h"

#include <cmath>

namespace facetlab::rig {
namespace {

// A templated map's result as an optional: none where the map reports a miss.
template <typename Value, typename Map>
std::optional<Value> where_defined(Map map) {
  Value value;
  if (!map(&value)) return std::nullopt;
  return value;
}

}  // namespace

std::optional<Eigen::Vector2d> pixel_from_screen_point(const Rig& rig,
                                                       const Eigen::Vector3d& point_in_rig) {
  return where_defined<Eigen::Vector2d>([&](Eigen::Vector2d* pixel) {
    return pixel_from_screen_point<double>(rig, point_in_rig, pixel);
  });
}

std::optional<Eigen::Vector3d> screen_point_from_pixel(const Rig& rig,
                                                       const Eigen::Vector2d& pixel) {
  return where_defined<Eigen::Vector3d>(
      [&](Eigen::Vector3d* point) { return screen_point_from_pixel<double>(rig, pixel, point); });
}

Eigen::Vector3d direction_from_screen_point(const Rig& rig, const Eigen::Vector3d& point_in_rig) {
  return direction_from_screen_point<double>(rig, point_in_rig);
}

std::optional<Eigen::Vector3d> screen_point_from_direction(
    const Rig& rig, const Eigen::Vector3d& direction_in_rig) {
  return where_defined<Eigen::Vector3d>([&](Eigen::Vector3d* point) {
    return screen_point_from_direction<double>(rig, direction_in_rig, point);
  });
}

std::optional<Eigen::Vector2d> pixel_from_direction(const Rig& rig,
                                                    const Eigen::Vector3d& direction_in_rig) {
  return where_defined<Eigen::Vector2d>([&](Eigen::Vector2d* pixel) {
    return pixel_from_direction<double>(rig, direction_in_rig, pixel);
  });
}

std::optional<Eigen::Vector3d> direction_from_pixel(const Rig& rig, const Eigen::Vector2d& pixel) {
  return where_defined<Eigen::Vector3d>([&](Eigen::Vector3d* direction) {
    return direction_from_pixel<double>(rig, pixel, direction);
  });
}

bool pixel_in_image(const Camera& camera, const Eigen::Vector2d& pixel) {
  return pixel.x() >= -0.5 && pixel.x() < camera.width_px - 0.5 && pixel.y() >= -0.5 &&
         pixel.y() < camera.height_px - 0.5;
}

forward::Scene scene_for_rig(const Rig& rig) {
  forward::Scene scene;
  forward::SceneBeam beam;
  beam.direction_in_rig = rig.laser.direction_in_rig;
  beam.center_in_rig = rig.laser.through_in_rig;
  beam.radius_mm = rig.laser.radius_mm;
  beam.wavelength_nm = rig.laser.wavelength_nm;
  if (rig.laser.stokes_w_per_mm2) beam.stokes_w_per_mm2 = *rig.laser.stokes_w_per_mm2;
  beam.s_axis_in_rig = rig.laser.s_axis_in_rig;
  scene.beams.push_back(beam);
  scene.screen = rig.screen;
  scene.stone_pose = rig.stone_pose;
  return scene;
}

}  // namespace facetlab::rig
