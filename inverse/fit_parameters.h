#pragma once

// The free-facet parameterisation of a fit: every facet's unit normal (on the sphere, a
// ceres::SphereManifold) and distance, in the stone frame; and per photo the stone's seat
// pose, a small rotation (angle-axis, rad) and offset (mm) in the rig frame about the
// nominal stone centre, applied after the rig's nominal pose and the photo's turn:
//   x_in_rig = R(seat_aa) (R_nominal R_z(turn) x_in_stone) + t_nominal + seat_offset;
// and per photo the laser's tilt (inverse/laser_tilt.h).
// The storage is plain arrays, so Ceres parameter blocks point straight into it.

#include <array>
#include <set>
#include <vector>

#include "forward/cuts/plane.h"
#include "forward/scene.h"
#include "forward/stone.h"
#include "rig/rig.h"

namespace facetlab::inverse {

struct SeatPose {
  std::array<double, 3> rotation_aa{0.0, 0.0, 0.0};  // rad
  std::array<double, 3> offset_mm{0.0, 0.0, 0.0};
};

struct FitParameters {
  std::vector<std::array<double, 3>> normals_in_stone;  // unit
  std::vector<double> distances_mm;
  std::vector<SeatPose> seats;  // one per photo
  // Per photo, rad, about laser_tilt_axes; fitted only with a laser prior
  // (PriorSigmas::laser_tilt_deg > 0), else held at zero.
  std::vector<std::array<double, 2>> laser_tilts_rad;
};

// The facets whose normal or distance the photos do not determine: held at their prior.
struct HeldFacets {
  std::set<int> normals, distances;  // facet indices
  bool empty() const { return normals.empty() && distances.empty(); }
  std::size_t size() const { return normals.size() + distances.size(); }
};

// CAD values, zero seat perturbations and zero laser tilts.
FitParameters initial_parameters(const forward::Stone& cad, int photos);

// Every facet's plane (unit normal, distance) in the stone frame, indexed by facet.
std::vector<forward::Plane<double>> planes_in_stone(const FitParameters& parameters);

// The stone with the parameters' facets (name, group, material, edges of the CAD).
forward::Stone stone_from_parameters(const forward::Stone& cad, const FitParameters& parameters);

// The rotation carrying the stone frame to the rig frame before the seat perturbation:
// R_nominal R_z(turn).
Eigen::Matrix3d seat_base_rotation(const rig::Rig& rig, double turn_deg);

// The full rig_from_stone pose of a photo.
forward::StonePose photo_pose(const rig::Rig& rig, double turn_deg, const SeatPose& seat);

}  // namespace facetlab::inverse
