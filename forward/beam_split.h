#pragma once

// Splitting a collimated beam among the facets of a convex stone (thesis ch. 6, the "split"
// edges S of the beam graph): the purely geometric step before reflection and refraction.
//
// A beam is a bundle of parallel rays along the unit direction d with a convex polygonal
// cross-section in the plane through `origin` perpendicular to d, in 2D coordinates along
// the orthonormal (u, w), u x w = d. Seen along d, the facets a beam can reach project
// (orthographically, along d) onto that plane as convex polygons that tile the stone's
// silhouette: the front facets (normal . d < 0) for a beam arriving from outside, the back
// facets (normal . d > 0) for a beam travelling inside. Each piece of the beam is its
// cross-section intersected with one projected facet.
//
// Tolerances (all relative, so a stone in mm or in m behaves the same):
// - Clipping: scale = the larger of the largest absolute 2D coordinate and the bounding-box
//   diagonal of the beam's cross-section and all projected facets. A vertex within
//   kClipLengthRelative (1e-13) x scale of a clip line counts as on it, and a vertex that
//   close to its neighbour is merged with it (polygon2.h). Neighbouring projected facets
//   share their vertices bit for bit and the side test is antisymmetric, so a beam vertex on
//   a shared edge or stone vertex goes to one side or is "on" for both: no gaps, no overlaps.
// - Slivers: a piece with area below sliver_area_fraction (default kSliverAreaFraction =
//   1e-12) x the beam's area is dropped and its area added to sliver_area_mm2 (the tracer
//   counts its flux as untraced). Grazing facets (normal . d near 0) produce such pieces.
//   A piece narrower than the clip length tolerance can vanish in clipping; its area
//   (< 1e-13 x scale x its length) then ends in missed_area_mm2.
// - Facets seen exactly edge-on (normal . d == 0) project to segments and are skipped.
// - Area bookkeeping: missed_area_mm2 = max(0, beam area - pieces - slivers). For a beam
//   from outside that is the part passing beside the stone; for a beam inside the stone it
//   is rounding only (~1e-16 x scale^2) and should be counted as untraced.
// - 3D hit points: a piece vertex's ray meets the facet plane at t = (distance - n . p) /
//   (n . d); its rounding grows like 1/|n . d|, which is why grazing pieces are slivers.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "forward/polygon2.h"
#include "forward/stone.h"
#include "forward/stone_geometry.h"

namespace facetlab::forward {

inline constexpr double kSliverAreaFraction = 1e-12;

// The stone's facet polygons with, for each side, the facet across it; prepared once per
// stone so that splitting many beams does not rebuild the adjacency.
struct StoneFaces {
  struct Face {
    int facet = -1;                                              // index into the stone's facets
    Eigen::Vector3d normal_in_stone = Eigen::Vector3d::UnitZ();  // outward, unit
    double distance_mm = 0.0;
    std::vector<int> polygon;    // vertex indices, counter-clockwise seen from outside
    std::vector<int> neighbour;  // facet across the side polygon[k] -> polygon[k + 1]
  };
  std::vector<Eigen::Vector3d> vertices_in_stone;
  std::vector<Face> faces;         // the facets that bound the solid (redundant ones left out)
  std::vector<int> face_of_facet;  // per stone facet: index into faces, or -1 if redundant
};

// Throws std::invalid_argument when `geometry` was not computed from `facets`.
StoneFaces make_stone_faces(const std::vector<Facet>& facets, const StoneGeometry& geometry);

struct Beam {
  Eigen::Vector3d direction_in_stone = -Eigen::Vector3d::UnitZ();  // unit
  Eigen::Vector3d origin_in_stone = Eigen::Vector3d::Zero();       // where 2D coordinates are 0
  Eigen::Vector3d u_in_stone = Eigen::Vector3d::UnitX();           // unit, perpendicular to d
  Eigen::Vector3d w_in_stone = Eigen::Vector3d::UnitY();           // d x u, so that u x w = d
  ConvexPolygon2 cross_section_mm;                                 // in (u, w), counter-clockwise
};

// A beam along `direction` (normalised here) with u = direction.unitOrthogonal().
Beam make_beam(const Eigen::Vector3d& direction, const Eigen::Vector3d& origin_in_stone,
               ConvexPolygon2 cross_section_mm);

// The point of the cross-section plane with 2D coordinates `point_mm`.
Eigen::Vector3d beam_point_in_stone(const Beam& beam, const Eigen::Vector2d& point_mm);
// The 2D coordinates of the orthographic projection (along d) of a 3D point.
Eigen::Vector2d beam_coordinates_mm(const Beam& beam, const Eigen::Vector3d& point_in_stone);

enum class BeamStart {
  outside_stone,  // reaches the front facets, normal . d < 0
  inside_stone,   // reaches the back facets, normal . d > 0
};

// A facet projected along the beam direction into the beam's (u, w) plane, counter-clockwise;
// side k carries the stone edge between this facet and the one across it.
struct ProjectedFacet {
  int facet = -1;
  ConvexPolygon2 polygon_mm;
};

// The facets a beam starting as `start` reaches, projected; they tile the silhouette.
std::vector<ProjectedFacet> project_facets(const StoneFaces& stone, const Beam& beam,
                                           BeamStart start);

// One sub-beam: the part of the beam that hits one facet.
struct BeamPiece {
  int facet = -1;
  ConvexPolygon2 cross_section_mm;  // in the beam's (u, w) plane; labels as in polygon2.h
  double area_mm2 = 0.0;            // of the cross-section (perpendicular to d)
  // Per cross-section vertex: where its ray meets the facet plane, and the path length to
  // there along d from the start facet's plane (inside beams given a start facet) or from
  // the cross-section plane (otherwise; negative when the plane lies beyond the facet).
  std::vector<Eigen::Vector3d> hit_points_in_stone;
  std::vector<double> path_mm;
};

struct BeamSplit {
  std::vector<BeamPiece> pieces;  // in the order of the stone's facets
  double beam_area_mm2 = 0.0;
  double missed_area_mm2 = 0.0;  // see the tolerances above
  double sliver_area_mm2 = 0.0;
};

struct SplitOptions {
  double sliver_area_fraction = kSliverAreaFraction;
  std::string source = "beam";  // names the beam in error messages
};

// Throws InputError (located at options.source) for a beam that is not a unit direction
// with an orthonormal right-handed (u, w) and a finite, convex, counter-clockwise
// cross-section with one label per side.
BeamSplit split_beam_from_outside(const StoneFaces& stone, const Beam& beam,
                                  const SplitOptions& options = {});

// A beam inside the stone, leaving facet `start_facet` (index into the stone's facets, or -1
// when path lengths should be measured from the cross-section plane). Also throws InputError
// when the start facet does not face against the beam (normal . d must be < 0).
BeamSplit split_beam_inside(const StoneFaces& stone, const Beam& beam, int start_facet,
                            const SplitOptions& options = {});

}  // namespace facetlab::forward
