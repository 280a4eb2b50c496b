#pragma once

// Predicted traces: the stone traced on a rig (forward::trace_scene), each exit beam that
// reaches the screen and the image turned into what the fit needs to move it.
//
// A trace's pixel is the energy centroid of its light in the image, computed as the
// renderer does (render/photo_renderer.h): the exit cross-section cut into small triangles,
// each carried along the beam to the screen and projected through the camera. The fit moves
// one ray per beam instead, the central ray: the input ray that leaves through the centroid
// of the exit cross-section (the map from entry to exit along a fixed path is affine, so it
// is the centroid of the input region feeding the beam). Its start on the laser is fixed
// between re-simulations, and the small difference between the energy centroid and the
// central ray's pixel (projection is not affine; the beam's clipping changes as facets
// move) is carried as a constant correction that each re-simulation renews.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "forward/scene.h"
#include "forward/stone.h"
#include "rig/rig.h"

namespace facetlab::inverse {

struct PredictedBeam {
  int exit_beam = -1;     // index in the TraceResult's exit beams
  std::vector<int> path;  // facet indices
  std::string events;     // "R" or "T R... T"
  double flux_w = 0.0;
  Eigen::Vector3d start_in_rig = Eigen::Vector3d::Zero();  // central ray's start, on the laser
  Eigen::Vector3d start_direction_in_rig = -Eigen::Vector3d::UnitZ();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();          // energy centroid in the image
  Eigen::Vector2d correction_px = Eigen::Vector2d::Zero();  // pixel - central ray's pixel
  // How the correction and the flux change with facet distances, about the distances of
  // the prediction (inverse/distance_slopes.h); empty unless the fit asked for them.
  struct DistanceSlope {
    int facet = -1;
    double distance_mm = 0.0;  // the facet's distance when the slope was taken
    Eigen::Vector2d correction_px_per_mm = Eigen::Vector2d::Zero();
    double log10_flux_per_mm = 0.0;
  };
  std::vector<DistanceSlope> distance_slopes;
  // How uncertain flux_w is (decades) because the facet distances are
  // (inverse/flux_agreement.h, distance_flux_sigma); 0 when not known.
  double log10_flux_sigma = 0.0;
  // The image directions (rad, from +u toward +v) in which the beam's edge protrusions leave
  // its trace (rig/protrusion_angles.h); empty for a stone without rounded edges.
  std::vector<double> protrusion_angles_rad;
};

struct PredictionOptions {
  forward::TraceLimits limits;
  double min_flux_rel = 1e-4;   // of the brightest trace in the image
  double edge_margin_px = 4.0;  // traces whose centroid is this close to the border are left out
  int subdivisions = 4;         // each fan triangle is cut into subdivisions^2 cells
  // Predict the edge protrusions (analytic model, thesis ch. 8.3) when the stone's edges are
  // rounded; a stone without rounding is traced without them either way.
  bool protrusions = true;
};

// The stone at rig_from_stone on the rig, its visible traces (in the image, outside the
// laser hole, above the flux threshold), brightest first.
std::vector<PredictedBeam> predict_traces(const forward::Stone& stone,
                                          const forward::StonePose& rig_from_stone,
                                          const rig::Rig& rig, const PredictionOptions& options);

// The facet names of a path joined by spaces, for reports.
std::string path_names(const forward::Stone& stone, const std::vector<int>& path);

}  // namespace facetlab::inverse
