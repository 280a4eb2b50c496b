#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "forward/material.h"

namespace facetlab::forward {

// One plane of the stone: the solid is normal_in_stone . x <= distance_mm (stone frame, mm).
struct Facet {
  std::string name;
  std::string group;  // table, crown, girdle, pavilion, culet, side, ...
  Eigen::Vector3d normal_in_stone = Eigen::Vector3d::UnitZ();  // outward, unit length
  double distance_mm = 0.0;
};

// How the edge between two facets is rounded (thesis ch. 8). The cross-section of the rounded
// edge is described by its curvature as the surface normal turns from facet a's normal to
// facet b's: a constant radius is one value; a profile gives curvature at evenly spaced
// steps of that turn (linear in between), so flatter or sharper edge middles can be modelled.
struct EdgeProfile {
  double radius_mm = 0.0;                // used when curvature_per_mm is empty
  std::vector<double> curvature_per_mm;  // 1/mm, samples along the turn, >= 2 values
};

struct EdgeOverride {
  std::string facet_a;
  std::string facet_b;
  EdgeProfile profile;
};

struct EdgeRounding {
  double rounding_radius_mm = 0.0;  // every edge, unless overridden
  std::vector<EdgeOverride> overrides;
};

// The parametric cut a stone was made from, so that a fit can move the same parameters.
struct CutSource {
  std::string type;                          // "chaton", "round_brilliant", ...
  std::map<std::string, double> parameters;  // in the cut's documented units (deg, %, mm)
};

struct Stone {
  std::string name;
  Material material;
  std::vector<Facet> facets;
  std::optional<EdgeRounding> edges;
  std::optional<CutSource> cut;

  // Index of the facet named `name`, or -1.
  int facet_index(const std::string& facet_name) const;
};

}  // namespace facetlab::forward
