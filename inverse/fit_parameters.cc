#include "inverse/fit_parameters.h"

#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <cmath>

#include "util/math.h"

namespace facetlab::inverse {

FitParameters initial_parameters(const forward::Stone& cad, int photos) {
  FitParameters p;
  for (const forward::Facet& facet : cad.facets) {
    const Eigen::Vector3d n = facet.normal_in_stone.normalized();
    p.normals_in_stone.push_back({n.x(), n.y(), n.z()});
    p.distances_mm.push_back(facet.distance_mm);
  }
  p.seats.assign(photos, SeatPose{});
  p.laser_tilts_rad.assign(photos, {0.0, 0.0});
  return p;
}

std::vector<forward::Plane<double>> planes_in_stone(const FitParameters& parameters) {
  std::vector<forward::Plane<double>> planes(parameters.distances_mm.size());
  for (std::size_t f = 0; f < planes.size(); ++f) {
    const auto& n = parameters.normals_in_stone[f];
    planes[f].normal = Eigen::Vector3d(n[0], n[1], n[2]).normalized();
    planes[f].distance_mm = parameters.distances_mm[f];
  }
  return planes;
}

forward::Stone stone_from_parameters(const forward::Stone& cad, const FitParameters& parameters) {
  forward::Stone stone = cad;
  for (std::size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& n = parameters.normals_in_stone[i];
    stone.facets[i].normal_in_stone = Eigen::Vector3d(n[0], n[1], n[2]).normalized();
    stone.facets[i].distance_mm = parameters.distances_mm[i];
  }
  return stone;
}

Eigen::Matrix3d seat_base_rotation(const rig::Rig& rig, double turn_deg) {
  const double turn_rad = turn_deg * kPi / 180.0;
  return rig.stone_pose.rig_from_stone_rotation *
         Eigen::AngleAxisd(turn_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

forward::StonePose photo_pose(const rig::Rig& rig, double turn_deg, const SeatPose& seat) {
  Eigen::Matrix3d seat_rotation;
  ceres::AngleAxisToRotationMatrix(seat.rotation_aa.data(),
                                   ceres::ColumnMajorAdapter3x3(seat_rotation.data()));
  forward::StonePose pose;
  pose.rig_from_stone_rotation = seat_rotation * seat_base_rotation(rig, turn_deg);
  pose.rig_from_stone_translation_mm =
      rig.stone_pose.rig_from_stone_translation_mm +
      Eigen::Vector3d(seat.offset_mm[0], seat.offset_mm[1], seat.offset_mm[2]);
  return pose;
}

}  // namespace facetlab::inverse
