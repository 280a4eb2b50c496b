#pragma once

// Edge protrusions of exit beams (thesis ch. 8.3-8.4). Each stone edge that cut a side of a
// beam's cross-section is rounded: its normal turns from the beam's facet a to the facet b
// across the edge, and each turn alpha sends an edge ray on its own direction. The edge rays
// are carried through the rest of the beam's path:
// - analytic: along the beam's facet planes, with the tangent at the trace (alpha = 0) from
//   the linearised Snell law; the curve is sampled coarsely to find a total reflection;
// - sampled: each edge ray is traced through the stone's actual facets, and the protrusion
//   stops where a ray is totally reflected or meets a facet off the beam's path (Fig. 8.14).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "forward/beam_split.h"
#include "forward/scene.h"
#include "forward/stone.h"
#include "forward/trace_result.h"

namespace facetlab::forward {

// A side of an exit beam's cross-section cut by the edge between two facets, with its
// midpoint where the beam leaves the stone.
struct BeamEdgeSide {
  int facet_a = -1;
  int facet_b = -1;
  Eigen::Vector3d midpoint_in_stone = Eigen::Vector3d::Zero();
};

// An exit beam's history in the stone frame, as the tracer knows it.
struct ExitPath {
  Eigen::Vector3d input_direction_in_stone = -Eigen::Vector3d::UnitZ();
  std::vector<int> path;  // facet per event
  std::string events;     // 'R' / 'T' per event; the first is from outside
  std::vector<BeamEdgeSide> sides;
};

struct ProtrusionSetup {
  const Stone* stone = nullptr;
  const StoneFaces* faces = nullptr;  // for sampled edge rays
  const Screen* screen = nullptr;
  Eigen::Matrix3d rig_from_stone = Eigen::Matrix3d::Identity();
  Eigen::Vector3d rig_from_stone_t_mm = Eigen::Vector3d::Zero();
  double n_stone = 1.5;
  EdgeModel model = EdgeModel::kAnalytic;
  int samples = 32;  // turns sampled by the sampled model (the analytic one uses 8)
};

// The edge's rounding: constant radius and curvature samples from facet a to facet b (as
// the beam names them), or radius 0 for a sharp edge (no protrusion).
EdgeProfile edge_profile(const Stone& stone, int facet_a, int facet_b);

// The protrusions of one exit beam, one per rounded edge among its sides.
std::vector<Protrusion> exit_beam_protrusions(const ProtrusionSetup& setup, const ExitPath& exit);

// Where the ray p + t d (rig frame) meets the screen: t > 0, or a negative value when it
// does not (far screens included). Sphere screens are met from inside.
double screen_distance_mm(const Screen& screen, const Eigen::Vector3d& p_in_rig,
                          const Eigen::Vector3d& d_in_rig);
// The screen's unit normal at a point on it.
Eigen::Vector3d screen_normal_at(const Screen& screen, const Eigen::Vector3d& point_in_rig);

}  // namespace facetlab::forward
