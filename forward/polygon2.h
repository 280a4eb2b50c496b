#pragma once

#include <Eigen/Core>
#include <vector>

namespace facetlab::forward {

// What cut one side of a beam's cross-section: the stone edge between two facets (the beam
// was split along that edge's shadow), or nothing (the side came from the beam's original
// outline). Edge protrusions (thesis ch. 8) are emitted from the labelled sides.
struct SideLabel {
  int facet_a = -1;  // the lower facet index of the edge, or -1 for "none"
  int facet_b = -1;  // the higher one

  static SideLabel none() { return {}; }
  static SideLabel stone_edge(int facet_one, int facet_two) {
    return facet_one < facet_two ? SideLabel{facet_one, facet_two}
                                 : SideLabel{facet_two, facet_one};
  }
  bool is_stone_edge() const { return facet_a >= 0; }
  friend bool operator==(const SideLabel& a, const SideLabel& b) {
    return a.facet_a == b.facet_a && a.facet_b == b.facet_b;
  }
  friend bool operator!=(const SideLabel& a, const SideLabel& b) { return !(a == b); }
};

// A convex polygon in a plane, counter-clockwise; side i runs from vertices[i] to
// vertices[(i + 1) % n] and carries side_labels[i]. Empty (no vertices) means "nothing".
struct ConvexPolygon2 {
  std::vector<Eigen::Vector2d> vertices;
  std::vector<SideLabel> side_labels;

  bool empty() const { return vertices.empty(); }
};

// The polygon with these vertices and every side labelled `label`.
ConvexPolygon2 labelled_polygon(std::vector<Eigen::Vector2d> vertices,
                                SideLabel label = SideLabel::none());

// Shoelace area, positive for counter-clockwise vertices. Summed relative to the first vertex
// so that a small polygon far from the origin keeps its digits.
double signed_area(const std::vector<Eigen::Vector2d>& vertices);
double area(const ConvexPolygon2& polygon);

// Area centroid; the vertex mean for a polygon of zero area; (0, 0) for an empty one.
Eigen::Vector2d centroid(const ConvexPolygon2& polygon);

// The half-plane left of the directed line from -> to (where a counter-clockwise polygon's
// interior lies relative to its side from -> to). Sides created by clipping with it get `label`.
struct HalfPlane2 {
  Eigen::Vector2d from;
  Eigen::Vector2d to;
  SideLabel label;
};

// Signed distance of `point` from the half-plane's line, positive on the kept (left) side.
// It is computed from the lexicographically smaller end point, so the half-plane and its
// reverse give exactly opposite values: two polygons sharing a side classify every point
// consistently, and neighbouring clip results share their vertices bit for bit.
double signed_distance(const HalfPlane2& half_plane, const Eigen::Vector2d& point);

// Tolerances of clipping, absolute in the polygons' length unit.
struct ClipTolerance {
  // A vertex within this distance of a clip line counts as on it (kept, and not cut); a
  // vertex within this distance of its predecessor is merged with it.
  double length = 0.0;
  // A result with less area than this is empty.
  double min_area = 0.0;
};

// Relative factors of default_tolerance: double rounding in the side tests is ~1e-16 of the
// coordinates' magnitude, so 1e-13 leaves a margin of ~1000 and still moves areas by at most
// 1e-13 x perimeter in the rare near-degenerate case.
inline constexpr double kClipLengthRelative = 1e-13;
inline constexpr double kClipAreaRelative = 1e-13;

// What default_tolerance needs of polygons: their joint bounding box and largest absolute
// coordinate. Points added in any order give the same extent, to the bit.
struct PolygonExtent {
  Eigen::Vector2d low = Eigen::Vector2d::Constant(INFINITY);
  Eigen::Vector2d high = Eigen::Vector2d::Constant(-INFINITY);
  double largest_coordinate = 0.0;
  bool empty() const { return !(low.x() <= high.x()); }
  void add(const Eigen::Vector2d& point);
  void add(const PolygonExtent& other);
};

PolygonExtent extent_of(const ConvexPolygon2& polygon);

// Whether two extents' boxes lie apart by more than `tolerance`: their polygons then share
// nothing (intersect's first test).
bool extents_apart(const PolygonExtent& a, const PolygonExtent& b, double tolerance);

// kClipLengthRelative x scale and kClipAreaRelative x scale^2, where scale is the larger of
// the polygons' largest absolute coordinate and their joint bounding-box diagonal (rounding
// grows with the coordinates, not only with the size).
ClipTolerance default_tolerance(const ConvexPolygon2& a, const ConvexPolygon2& b);
// The same from the polygons' joint extent (a beam's split takes it from the corners of the
// facets it reaches, without building their outlines: forward/beam_split.cc).
ClipTolerance default_tolerance(const PolygonExtent& joint);

// Sutherland-Hodgman against one half-plane. Surviving sides keep their labels; the side
// created along the clip line gets the half-plane's label.
ConvexPolygon2 clip(const ConvexPolygon2& subject, const HalfPlane2& keep,
                    const ClipTolerance& tolerance);

// subject intersected with clipper (clipped by each side line of clipper in turn). Sides from
// subject keep their labels; sides created by clipper's side lines get that side's label.
ConvexPolygon2 intersect(const ConvexPolygon2& subject, const ConvexPolygon2& clipper,
                         const ClipTolerance& tolerance);
ConvexPolygon2 intersect(const ConvexPolygon2& subject, const ConvexPolygon2& clipper);

// True when the polygon has >= 3 finite vertices, one label per side, positive area, and
// turns left (or goes straight, within length_tolerance) at every vertex.
bool is_convex_ccw(const ConvexPolygon2& polygon, double length_tolerance);

}  // namespace facetlab::forward
