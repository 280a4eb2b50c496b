#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "forward/polygon2.h"

namespace facetlab::forward {

// A side of an exit beam's cross-section that a stone edge cut: the origin of an edge
// protrusion (thesis ch. 8).
struct ExitBeamEdge {
  int facet_a = -1;
  int facet_b = -1;
};

// How a protrusion stops as the edge normal turns from facet a's toward facet b's (thesis
// Fig. 8.14): it reaches the neighbouring beam's trace (the whole turn), its edge rays are
// totally reflected where the beam was transmitted, or they leave the beam's facet path.
enum class ProtrusionEnd { kTrace, kTotalReflection, kDiverged };

// One edge ray of a protrusion, at the turn alpha of the edge normal from facet a's.
struct ProtrusionPoint {
  double turn_rad = 0.0;
  Eigen::Vector3d direction_in_rig = Eigen::Vector3d::UnitZ();  // after its last event
  std::optional<Eigen::Vector3d> screen_in_rig;                 // none for a far screen or miss
  // Flux per radian of turn relative to that at alpha = 0 (the beam's own side): edge radius
  // of curvature x projected width x unpolarised Fresnel factors (thesis ch. 8.5.1).
  double flux_rel = 0.0;
};

// The edge rays of one stone edge that bounds an exit beam (thesis ch. 8.3-8.4). facet_a is
// the facet the beam met at that edge (step `step` of its path), facet_b the one across.
struct Protrusion {
  int facet_a = -1;
  int facet_b = -1;
  int step = -1;                                             // index into the beam's path
  Eigen::Vector3d tangent_in_rig = Eigen::Vector3d::Zero();  // unit, perpendicular to the beam
  std::optional<Eigen::Vector3d> screen_tangent_in_rig;      // unit, of the curve on the screen
  ProtrusionEnd end = ProtrusionEnd::kTrace;
  double turn_rad = 0.0;      // angle between the two facets' normals
  double end_turn_rad = 0.0;  // last turn whose edge ray reached the screen side of the stone
  std::vector<ProtrusionPoint> curve;
  // The edge rays' cone (axis through the apex, cos of its half angle) when it reaches the
  // screen unbent: when the edge is the beam's last event. A plane screen cuts it in a conic,
  // a sphere centred on the apex in a circle.
  bool exact_cone = false;
  Eigen::Vector3d cone_apex_in_rig = Eigen::Vector3d::Zero();
  Eigen::Vector3d cone_axis_in_rig = Eigen::Vector3d::UnitZ();
  double cone_cos_half_angle = 1.0;
};

// Where an exit beam's cross-section lands on the screen.
struct ScreenTrace {
  std::vector<Eigen::Vector3d> polygon_in_rig;  // the cross-section's vertices on the screen
  Eigen::Vector3d centroid_in_rig = Eigen::Vector3d::Zero();
  double area_mm2 = 0.0;
  double irradiance_w_per_mm2 = 0.0;  // flux / area
};

// A leaf of the beam tree: a beam that left the stone (or was reflected off it).
struct ExitBeam {
  int input_beam = 0;
  double wavelength_nm = 0.0;
  Eigen::Vector3d direction_in_rig = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d s_axis_in_rig = Eigen::Vector3d::UnitX();  // Stokes reference frame
  Eigen::Vector4d stokes_w = Eigen::Vector4d::Zero();        // Stokes vector of radiant flux
  double flux_w = 0.0;                                       // stokes_w[0]
  double area_mm2 = 0.0;  // cross-section perpendicular to the direction
  Eigen::Vector3d centroid_in_rig =
      Eigen::Vector3d::Zero();  // of the cross-section, where it left the stone
  std::vector<Eigen::Vector3d> cross_section_in_rig;  // its vertices, where it left
  std::vector<int> path;                // facet indices, ending with the facet it leaves through
  std::string events;                   // "R" for a beam reflected off the stone, else "T...T"
  int depth = 0;                        // number of interactions (= events.size())
  std::vector<ExitBeamEdge> edges;      // stone edges that cut its sides
  std::vector<Protrusion> protrusions;  // with a rounded-edge model (scene model.edges)
  std::optional<ScreenTrace> screen;    // none for a far screen, a miss, or the laser hole
  int tree_node = -1;                   // node index in the BeamTree, when one is recorded
};

// Energy bookkeeping: input = exited + absorbed + untraced + missed (to ~1e-12 relative).
struct EnergyBalance {
  double input_w = 0.0;
  double exited_w = 0.0;
  double absorbed_w = 0.0;
  double untraced_w = 0.0;  // left by the depth, flux or beam-count limits and by slivers
  double missed_w = 0.0;    // passed beside the stone
  double relative_error() const {
    return input_w > 0 ? std::abs(input_w - exited_w - absorbed_w - untraced_w - missed_w) / input_w
                       : 0.0;
  }
};

// Beam tree (thesis ch. 6.2): nodes are beam segments; edges S (split), R (reflection),
// T (transmission). The root of each input beam's tree has depth 1.
struct BeamTreeNode {
  int parent = -1;
  char edge = ' ';  // 'S', 'R', 'T' for the edge from the parent; ' ' for a root
  int facet = -1;   // facet of the split / interaction
  int depth = 1;    // seed's nodedepth
  bool is_input = false;
  bool is_exit = false;
  Eigen::Vector3d direction_in_stone = Eigen::Vector3d::Zero();
  Eigen::Vector4d stokes_w = Eigen::Vector4d::Zero();
  Eigen::Matrix4d mueller = Eigen::Matrix4d::Identity();  // of the edge from the parent
  double area_mm2 = 0.0;
};

struct BeamTree {
  std::vector<BeamTreeNode> nodes;
};

struct TraceResult {
  std::vector<ExitBeam> exit_beams;
  EnergyBalance energy;
  long beams_created = 0;
  bool stopped_by_beam_limit = false;
  std::vector<std::string> facet_names;  // to print paths
  std::optional<BeamTree> tree;
  // Which effects were modelled, so results say what they include.
  bool polarisation = true;
  bool absorption = false;
  bool dispersion = false;
};

}  // namespace facetlab::forward
