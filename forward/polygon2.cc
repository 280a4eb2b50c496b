#include "forward/polygon2.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace facetlab::forward {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool lexicographically_less(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
}

enum class Side { kept, on_line, cut };

Side classify(double signed_distance_value, double tolerance) {
  if (signed_distance_value > tolerance) return Side::kept;
  if (signed_distance_value < -tolerance) return Side::cut;
  return Side::on_line;
}

// Where the segment p-q crosses the clip line, given the signed distances of its ends (of
// strictly opposite signs). Computed from the lexicographically smaller end so the same
// segment traversed either way gives the same point.
Eigen::Vector2d crossing(Eigen::Vector2d p, Eigen::Vector2d q, double sp, double sq) {
  if (lexicographically_less(q, p)) {
    std::swap(p, q);
    std::swap(sp, sq);
  }
  return p + (sp / (sp - sq)) * (q - p);
}

// Drops each vertex that lies within `tolerance` of its successor: its outgoing side is
// degenerate, and the successor carries the label of the side that continues.
ConvexPolygon2 without_near_duplicates(const ConvexPolygon2& polygon, double tolerance) {
  ConvexPolygon2 out;
  const size_t n = polygon.vertices.size();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& next = polygon.vertices[(k + 1) % n];
    if ((polygon.vertices[k] - next).norm() <= tolerance) continue;
    out.vertices.push_back(polygon.vertices[k]);
    out.side_labels.push_back(polygon.side_labels[k]);
  }
  return out;
}

ConvexPolygon2 finished(const ConvexPolygon2& raw, const ClipTolerance& tolerance) {
  ConvexPolygon2 out = without_near_duplicates(raw, tolerance.length);
  if (out.vertices.size() < 3) return {};
  const double a = area(out);
  if (!(a > 0.0) || a < tolerance.min_area) return {};
  return out;
}

}  // namespace

ConvexPolygon2 labelled_polygon(std::vector<Eigen::Vector2d> vertices, SideLabel label) {
  ConvexPolygon2 polygon;
  polygon.side_labels.assign(vertices.size(), label);
  polygon.vertices = std::move(vertices);
  return polygon;
}

double signed_area(const std::vector<Eigen::Vector2d>& vertices) {
  if (vertices.size() < 3) return 0.0;
  double twice = 0.0;
  for (size_t k = 1; k + 1 < vertices.size(); ++k) {
    twice += cross(vertices[k] - vertices[0], vertices[k + 1] - vertices[0]);
  }
  return 0.5 * twice;
}

double area(const ConvexPolygon2& polygon) {
  return signed_area(polygon.vertices);
}

Eigen::Vector2d centroid(const ConvexPolygon2& polygon) {
  const auto& v = polygon.vertices;
  if (v.empty()) return Eigen::Vector2d::Zero();
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  double twice_area = 0.0;
  for (size_t k = 1; k + 1 < v.size(); ++k) {
    // Fan triangle (v0, vk, vk+1): centroid at the mean of its corners.
    const double twice = cross(v[k] - v[0], v[k + 1] - v[0]);
    weighted += twice * (v[k] - v[0] + v[k + 1] - v[0]) / 3.0;
    twice_area += twice;
  }
  if (twice_area == 0.0) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : v) mean += p;
    return mean / static_cast<double>(v.size());
  }
  return v[0] + weighted / twice_area;
}

double signed_distance(const HalfPlane2& half_plane, const Eigen::Vector2d& point) {
  const Eigen::Vector2d& a = half_plane.from;
  const Eigen::Vector2d& b = half_plane.to;
  if (lexicographically_less(b, a)) {
    return -cross(a - b, point - b) / (a - b).norm();
  }
  return cross(b - a, point - a) / (b - a).norm();
}

void PolygonExtent::add(const Eigen::Vector2d& point) {
  low = low.cwiseMin(point);
  high = high.cwiseMax(point);
  largest_coordinate = std::max(largest_coordinate, point.cwiseAbs().maxCoeff());
}

void PolygonExtent::add(const PolygonExtent& other) {
  low = low.cwiseMin(other.low);
  high = high.cwiseMax(other.high);
  largest_coordinate = std::max(largest_coordinate, other.largest_coordinate);
}

PolygonExtent extent_of(const ConvexPolygon2& polygon) {
  PolygonExtent extent;
  for (const auto& v : polygon.vertices) extent.add(v);
  return extent;
}

bool extents_apart(const PolygonExtent& a, const PolygonExtent& b, double tolerance) {
  return (a.low.array() > b.high.array() + tolerance).any() ||
         (b.low.array() > a.high.array() + tolerance).any();
}

ClipTolerance default_tolerance(const PolygonExtent& joint) {
  const double diagonal = joint.empty() ? 0.0 : (joint.high - joint.low).norm();
  const double scale = std::max(joint.largest_coordinate, diagonal);
  return {kClipLengthRelative * scale, kClipAreaRelative * scale * scale};
}

ClipTolerance default_tolerance(const ConvexPolygon2& a, const ConvexPolygon2& b) {
  PolygonExtent joint = extent_of(a);
  joint.add(extent_of(b));
  return default_tolerance(joint);
}

ConvexPolygon2 clip(const ConvexPolygon2& subject, const HalfPlane2& keep,
                    const ClipTolerance& tolerance) {
  const size_t n = subject.vertices.size();
  if (n < 3) return {};
  std::vector<double> distance(n);
  std::vector<Side> side(n);
  bool any_kept = false;
  bool any_cut = false;
  for (size_t k = 0; k < n; ++k) {
    distance[k] = signed_distance(keep, subject.vertices[k]);
    side[k] = classify(distance[k], tolerance.length);
    any_kept |= side[k] == Side::kept;
    any_cut |= side[k] == Side::cut;
  }
  if (!any_cut) return subject;
  if (!any_kept) return {};

  ConvexPolygon2 raw;
  const auto emit = [&raw](const Eigen::Vector2d& p, SideLabel label) {
    raw.vertices.push_back(p);
    raw.side_labels.push_back(label);
  };
  for (size_t k = 0; k < n; ++k) {
    const size_t next = (k + 1) % n;
    const Eigen::Vector2d& p = subject.vertices[k];
    const Eigen::Vector2d& q = subject.vertices[next];
    const SideLabel label = subject.side_labels[k];
    if (side[k] == Side::kept) {
      emit(p, label);
      if (side[next] == Side::cut) emit(crossing(p, q, distance[k], distance[next]), keep.label);
    } else if (side[k] == Side::on_line) {
      // Leaving for the cut side from a point on the line: the next kept side runs along it.
      emit(p, side[next] == Side::cut ? keep.label : label);
    } else if (side[next] == Side::kept) {
      emit(crossing(p, q, distance[k], distance[next]), label);
    }
  }
  return finished(raw, tolerance);
}

ConvexPolygon2 intersect(const ConvexPolygon2& subject, const ConvexPolygon2& clipper,
                         const ClipTolerance& tolerance) {
  if (subject.vertices.size() < 3 || clipper.vertices.size() < 3) return {};
  if (extents_apart(extent_of(subject), extent_of(clipper), tolerance.length)) return {};
  ConvexPolygon2 result = subject;
  const size_t m = clipper.vertices.size();
  for (size_t k = 0; k < m && !result.empty(); ++k) {
    const Eigen::Vector2d& a = clipper.vertices[k];
    const Eigen::Vector2d& b = clipper.vertices[(k + 1) % m];
    // A side shorter than the tolerance has no reliable direction; its neighbours' lines
    // bound the region to within the tolerance anyway.
    if ((b - a).norm() <= tolerance.length) continue;
    result = clip(result, {a, b, clipper.side_labels[k]}, tolerance);
  }
  return result;
}

ConvexPolygon2 intersect(const ConvexPolygon2& subject, const ConvexPolygon2& clipper) {
  return intersect(subject, clipper, default_tolerance(subject, clipper));
}

bool is_convex_ccw(const ConvexPolygon2& polygon, double length_tolerance) {
  const auto& v = polygon.vertices;
  const size_t n = v.size();
  if (n < 3 || polygon.side_labels.size() != n) return false;
  for (const auto& p : v) {
    if (!p.allFinite()) return false;
  }
  if (!(signed_area(v) > 0.0)) return false;
  // Every vertex left of (or on) every side: this also rejects polygons winding twice.
  for (size_t k = 0; k < n; ++k) {
    const HalfPlane2 side{v[k], v[(k + 1) % n], {}};
    if ((side.to - side.from).norm() <= length_tolerance) continue;
    for (const auto& p : v) {
      if (signed_distance(side, p) < -length_tolerance) return false;
    }
  }
  return true;
}

}  // namespace facetlab::forward
