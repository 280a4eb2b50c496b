#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "forward/stone.h"

namespace facetlab::forward {

// An edge of the polyhedron: its two end vertices and the two facets that meet along it.
struct PolyhedronEdge {
  int vertex_a = -1;
  int vertex_b = -1;
  int facet_left = -1;   // facet whose outline runs vertex_a -> vertex_b counter-clockwise
  int facet_right = -1;  // the other facet
};

// The solid bounded by a stone's facets, computed with exact predicates and constructions
// (CGAL Epeck) and rounded to double only at the end, so vertices where many facets meet
// (a culet, the table corners of a brilliant) come out as one vertex.
struct StoneGeometry {
  std::vector<Eigen::Vector3d> vertices_in_stone;  // mm
  std::vector<std::vector<int>> facet_polygons;    // per facet: vertex indices, CCW seen
                                                   // from outside; empty if redundant
  std::vector<PolyhedronEdge> edges;
  std::vector<std::string> redundant_facets;  // planes that do not bound the solid in an area
  std::vector<std::string> tiny_facets;       // bounding, but with area below the tolerance

  double volume_mm3 = 0.0;
  double surface_area_mm2 = 0.0;
  std::vector<double> facet_area_mm2;

  int euler_characteristic() const;  // V - E + F over the facets with a polygon
};

struct GeometryOptions {
  // Facets smaller than this fraction of the total surface are listed as tiny.
  double tiny_facet_area_fraction = 1e-9;
};

// Throws InputError (prefixed by `source`, e.g. the file name) when the facets do not bound
// a solid: fewer than 4 facets, an unbounded or empty intersection, NaN or non-unit normals.
StoneGeometry compute_geometry(const std::vector<Facet>& facets, const std::string& source,
                               const GeometryOptions& options = {});

}  // namespace facetlab::forward
