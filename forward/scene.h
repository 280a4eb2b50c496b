#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace facetlab::forward {

// A collimated input beam in the rig frame (origin at the nominal stone centre, +z toward
// the laser; a laser travels along -z). Its cross-section is a disc of radius_mm around
// `center_in_rig` (approximated by a regular polygon of circle_sides sides, whose area is
// the beam's area) or an explicit convex polygon given as 3D points in the plane
// perpendicular to `direction_in_rig` through the centre.
struct SceneBeam {
  Eigen::Vector3d direction_in_rig = -Eigen::Vector3d::UnitZ();  // unit
  Eigen::Vector3d center_in_rig = Eigen::Vector3d::Zero();
  double radius_mm = 0.0;                                          // > 0 for a disc
  std::vector<Eigen::Vector3d> polygon_in_rig;                     // else >= 3 points
  Eigen::Vector4d stokes_w_per_mm2 = Eigen::Vector4d(1, 0, 0, 0);  // irradiance Stokes vector
  // Reference direction of S1 (s-axis): unit, perpendicular to the direction. Defaults to
  // the rig x axis projected into the cross-section plane (or y when x is along the beam).
  std::optional<Eigen::Vector3d> s_axis_in_rig;
  double wavelength_nm = 589.3;
};

struct Screen {
  enum class Kind { kPlane, kSphere, kFar };
  Kind kind = Kind::kFar;
  Eigen::Vector3d point_in_rig = Eigen::Vector3d::Zero();    // plane: a point on it
  Eigen::Vector3d normal_in_rig = Eigen::Vector3d::UnitZ();  // plane: unit normal
  Eigen::Vector3d center_in_rig = Eigen::Vector3d::Zero();   // sphere
  double radius_mm = 0.0;                                    // sphere
  double hole_radius_mm = 0.0;  // laser hole around the screen's intersection with the axis
};

// The speed/accuracy knob: the tracer stops following a beam after max_depth interactions,
// when its flux falls below min_flux_rel x its input beam's flux (or min_flux_w), or when
// max_beams beams have been created. What it leaves is reported as untraced flux.
struct TraceLimits {
  int max_depth = 30;
  double min_flux_rel = 1e-6;
  double min_flux_w = 0.0;
  long max_beams = 2'000'000;
};

enum class EdgeModel { kOff, kAnalytic, kSampled, kNarrowFacets };

// Which effects to model (ARCHITECTURE: a scene models only what it needs). Absorption and
// dispersion follow from the material and the beams' wavelengths.
struct ModelOptions {
  bool polarisation = true;
  EdgeModel edges = EdgeModel::kOff;
  int edge_samples = 32;  // turns per edge of the sampled model (thesis ch. 8.4)
  int narrow_facets = 8;  // narrow facets per rounded edge of the narrow_facets model (Fig. 8.9)
  int circle_sides = 64;  // polygon approximating a disc-shaped beam
};

// Stone pose: x_in_rig = rig_from_stone_rotation * x_in_stone + rig_from_stone_translation_mm.
struct StonePose {
  Eigen::Matrix3d rig_from_stone_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rig_from_stone_translation_mm = Eigen::Vector3d::Zero();
};

struct Scene {
  std::vector<SceneBeam> beams;
  Screen screen;
  TraceLimits limits;
  ModelOptions model;
  StonePose stone_pose;
};

}  // namespace facetlab::forward
