#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "forward/polygon2.h"

namespace facetlab::forward {

// A side of an exit beam's cross-section that a stone edge cut: the origin of an edge
// protrusion (thesis ch. 8). The tangent is filled by the rounded-edge model (a later issue).
struct ExitBeamEdge {
  int facet_a = -1;
  int facet_b = -1;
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
  std::vector<int> path;              // facet indices, ending with the facet it leaves through
  std::string events;                 // "R" for a beam reflected off the stone, else "T...T"
  int depth = 0;                      // number of interactions (= events.size())
  std::vector<ExitBeamEdge> edges;    // stone edges that cut its sides
  std::optional<ScreenTrace> screen;  // none for a far screen, a miss, or the laser hole
  int tree_node = -1;                 // node index in the BeamTree, when one is recorded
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
