#include "forward/screen_geometry.h"

#include <cmath>

namespace facetlab::forward {

double screen_distance_mm(const Screen& s, const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  if (s.kind == Screen::Kind::kFar) return -1.0;
  if (s.kind == Screen::Kind::kPlane) {
    const double along = d.dot(s.normal_in_rig);
    if (std::abs(along) < 1e-15) return -1.0;
    return (s.point_in_rig - p).dot(s.normal_in_rig) / along;
  }
  // Sphere: the larger root of |p + t d - c|^2 = R^2 (the ray starts inside).
  const Eigen::Vector3d m = p - s.center_in_rig;
  const double b = m.dot(d);
  const double c = m.squaredNorm() - s.radius_mm * s.radius_mm;
  const double disc = b * b - c;
  if (disc < 0) return -1.0;
  return -b + std::sqrt(disc);
}

Eigen::Vector3d screen_normal_at(const Screen& s, const Eigen::Vector3d& point_in_rig) {
  if (s.kind == Screen::Kind::kSphere) return (point_in_rig - s.center_in_rig).normalized();
  return s.normal_in_rig;
}

std::optional<Eigen::Vector3d> screen_hole_center_in_rig(const Screen& screen) {
  if (screen.kind == Screen::Kind::kSphere) {
    return Eigen::Vector3d(screen.center_in_rig + Eigen::Vector3d(0, 0, screen.radius_mm));
  }
  if (screen.kind != Screen::Kind::kPlane) return std::nullopt;
  const double along = screen.normal_in_rig.z();
  if (std::abs(along) < 1e-15) return std::nullopt;
  return Eigen::Vector3d(0, 0, screen.point_in_rig.dot(screen.normal_in_rig) / along);
}

bool in_screen_hole(const Screen& screen, const Eigen::Vector3d& point_in_rig) {
  if (!(screen.hole_radius_mm > 0.0)) return false;
  const std::optional<Eigen::Vector3d> center = screen_hole_center_in_rig(screen);
  return center && (point_in_rig - *center).norm() < screen.hole_radius_mm;
}

std::optional<ScreenTrace> trace_on_screen(const Screen& s, const ExitBeam& exit) {
  if (s.kind == Screen::Kind::kFar) return std::nullopt;
  ScreenTrace trace;
  const Eigen::Vector3d& d = exit.direction_in_rig;
  for (const auto& p : exit.cross_section_in_rig) {
    const double t = screen_distance_mm(s, p, d);
    if (!(t > 0)) return std::nullopt;
    trace.polygon_in_rig.push_back(p + t * d);
  }
  const double t_centroid = screen_distance_mm(s, exit.centroid_in_rig, d);
  if (!(t_centroid > 0)) return std::nullopt;
  trace.centroid_in_rig = exit.centroid_in_rig + t_centroid * d;
  const Eigen::Vector3d normal = screen_normal_at(s, trace.centroid_in_rig);
  // A collimated beam's footprint: its perpendicular area over the cosine to the screen.
  const double cosine = std::abs(d.dot(normal));
  trace.area_mm2 = cosine > 0 ? exit.area_mm2 / cosine : INFINITY;
  trace.irradiance_w_per_mm2 = trace.area_mm2 > 0 ? exit.flux_w / trace.area_mm2 : 0.0;
  if (in_screen_hole(s, trace.centroid_in_rig)) return std::nullopt;
  return trace;
}

}  // namespace facetlab::forward
