#include "forward/beam_split.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr double kUnitTolerance = 1e-9;  // as for facet normals in compute_geometry

void check_beam(const Beam& beam, const std::string& source) {
  const auto fail = [&](const std::string& place, const std::string& problem) {
    throw InputError(located(source, place, problem));
  };
  const Eigen::Vector3d& d = beam.direction_in_stone;
  const Eigen::Vector3d& u = beam.u_in_stone;
  const Eigen::Vector3d& w = beam.w_in_stone;
  if (!d.allFinite() || std::abs(d.norm() - 1.0) > kUnitTolerance) {
    fail("direction", "must be a finite unit vector");
  }
  if (!beam.origin_in_stone.allFinite()) fail("origin", "must be a finite point");
  if (!u.allFinite() || !w.allFinite() || std::abs(u.norm() - 1.0) > kUnitTolerance ||
      std::abs(w.norm() - 1.0) > kUnitTolerance || std::abs(u.dot(d)) > kUnitTolerance ||
      std::abs(w.dot(d)) > kUnitTolerance || std::abs(u.dot(w)) > kUnitTolerance ||
      (u.cross(w) - d).norm() > kUnitTolerance) {
    fail("cross-section frame",
         "u and w must be orthonormal, perpendicular to the direction, with u x w = direction");
  }
  const ConvexPolygon2& section = beam.cross_section_mm;
  if (section.vertices.size() < 3) fail("cross-section", "needs at least 3 vertices");
  if (section.side_labels.size() != section.vertices.size()) {
    fail("cross-section", "needs one side label per vertex");
  }
  const ClipTolerance tolerance = default_tolerance(section, section);
  if (!is_convex_ccw(section, tolerance.length)) {
    fail("cross-section", "must be a finite convex polygon, counter-clockwise, of positive area");
  }
}

bool reaches(double normal_dot_direction, BeamStart start) {
  return start == BeamStart::outside_stone ? normal_dot_direction < 0.0
                                           : normal_dot_direction > 0.0;
}

// Every corner of the stone projected along the beam into its (u, w) plane. Every facet's
// projection reuses the same projected corner, so shared corners agree bit for bit
// between neighbouring facets.
std::vector<Eigen::Vector2d> projected_corners(const StoneFaces& stone, const Beam& beam) {
  std::vector<Eigen::Vector2d> corners;
  corners.reserve(stone.vertices_in_stone.size());
  for (const auto& v : stone.vertices_in_stone) corners.push_back(beam_coordinates_mm(beam, v));
  return corners;
}

// A facet the beam reaches, known by its projected corners before its outline is built:
// a split clips the beam against the few whose extent meets the beam's, and building
// every reaching facet's outline (a brilliant's ~28, for a beam that meets two or three)
// was a tenth of a fit's time, most of it allocation.
struct ReachingFacet {
  const StoneFaces::Face* face;
  bool front;            // normal . d < 0
  PolygonExtent extent;  // of its projected corners
};

std::vector<ReachingFacet> reaching_facets(const StoneFaces& stone, const Beam& beam,
                                           BeamStart start,
                                           const std::vector<Eigen::Vector2d>& corners) {
  std::vector<ReachingFacet> reaching;
  for (const auto& face : stone.faces) {
    const double normal_dot_direction = face.normal_in_stone.dot(beam.direction_in_stone);
    if (!reaches(normal_dot_direction, start)) continue;
    ReachingFacet facet{&face, normal_dot_direction < 0.0, {}};
    for (int v : face.polygon) facet.extent.add(corners[v]);
    reaching.push_back(facet);
  }
  return reaching;
}

// The facet's outline in the beam's plane, counter-clockwise seen from outside along
// -normal. (u, w) is right-handed about d, so a front facet (seen from outside looking
// along d) appears clockwise in (u, w) and is reversed; a back facet appears
// counter-clockwise already. Side k carries the stone edge across it.
ProjectedFacet outline(const ReachingFacet& reaching, const std::vector<Eigen::Vector2d>& corners) {
  const StoneFaces::Face& face = *reaching.face;
  ProjectedFacet facet;
  facet.facet = face.facet;
  const size_t n = face.polygon.size();
  facet.polygon_mm.vertices.reserve(n);
  facet.polygon_mm.side_labels.reserve(n);
  // The k-th corner of the outline: the facet's polygon, reversed for a front facet.
  const auto corner_index = [&](size_t k) { return reaching.front ? n - 1 - k : k; };
  for (size_t k = 0; k < n; ++k) {
    const size_t here = corner_index(k);
    const size_t next = corner_index((k + 1) % n);
    facet.polygon_mm.vertices.push_back(corners[face.polygon[here]]);
    // The side between polygon[here] and polygon[next] is polygon side min(...) of the
    // original order (or the closing side n-1 -> 0).
    const size_t side = (here + 1) % n == next ? here : next;
    facet.polygon_mm.side_labels.push_back(SideLabel::stone_edge(face.facet, face.neighbour[side]));
  }
  return facet;
}

// Clip tolerance common to all pieces of one split, so that both sides of a shared edge
// classify every point alike (see beam_split.h): the largest default_tolerance of the
// section with any reaching facet.
ClipTolerance split_tolerance(const PolygonExtent& section_extent,
                              const std::vector<ReachingFacet>& reaching) {
  ClipTolerance tolerance = default_tolerance(section_extent);
  for (const ReachingFacet& facet : reaching) {
    PolygonExtent joint = section_extent;
    joint.add(facet.extent);
    tolerance.length = std::max(tolerance.length, default_tolerance(joint).length);
  }
  tolerance.min_area = 0.0;  // slivers are the split's business
  return tolerance;
}

// Parameter t along d at which the ray from `point` meets the facet plane n . x = distance.
double plane_parameter(const StoneFaces::Face& face, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& direction) {
  return (face.distance_mm - face.normal_in_stone.dot(point)) / face.normal_in_stone.dot(direction);
}

BeamPiece make_piece(const StoneFaces::Face& face, ConvexPolygon2 section, double piece_area,
                     const Beam& beam, const StoneFaces::Face* start_face) {
  BeamPiece piece;
  piece.facet = face.facet;
  piece.area_mm2 = piece_area;
  const Eigen::Vector3d& d = beam.direction_in_stone;
  for (const auto& vertex : section.vertices) {
    const Eigen::Vector3d p = beam_point_in_stone(beam, vertex);
    const double t = plane_parameter(face, p, d);
    const double t_start = start_face ? plane_parameter(*start_face, p, d) : 0.0;
    piece.hit_points_in_stone.push_back(p + t * d);
    piece.path_mm.push_back(t - t_start);
  }
  piece.cross_section_mm = std::move(section);
  return piece;
}

const StoneFaces::Face* face_of(const StoneFaces& stone, int facet) {
  if (facet < 0 || facet >= static_cast<int>(stone.face_of_facet.size())) return nullptr;
  const int index = stone.face_of_facet[facet];
  return index < 0 ? nullptr : &stone.faces[index];
}

BeamSplit split(const StoneFaces& stone, const Beam& beam, BeamStart start,
                const StoneFaces::Face* start_face, const SplitOptions& options) {
  const std::vector<Eigen::Vector2d> corners = projected_corners(stone, beam);
  const std::vector<ReachingFacet> reaching = reaching_facets(stone, beam, start, corners);
  const PolygonExtent section_extent = extent_of(beam.cross_section_mm);
  const ClipTolerance tolerance = split_tolerance(section_extent, reaching);
  BeamSplit result;
  result.beam_area_mm2 = area(beam.cross_section_mm);
  const double sliver_limit = options.sliver_area_fraction * result.beam_area_mm2;
  double pieces_area = 0.0;
  for (const ReachingFacet& facet : reaching) {
    // intersect's first test, before the outline is built.
    if (extents_apart(section_extent, facet.extent, tolerance.length)) continue;
    ConvexPolygon2 section =
        intersect(beam.cross_section_mm, outline(facet, corners).polygon_mm, tolerance);
    if (section.empty()) continue;
    const double piece_area = area(section);
    if (piece_area < sliver_limit) {
      result.sliver_area_mm2 += piece_area;
      continue;
    }
    pieces_area += piece_area;
    result.pieces.push_back(
        make_piece(*facet.face, std::move(section), piece_area, beam, start_face));
  }
  result.missed_area_mm2 =
      std::max(0.0, result.beam_area_mm2 - pieces_area - result.sliver_area_mm2);
  return result;
}

}  // namespace

StoneFaces make_stone_faces(const std::vector<Facet>& facets, const StoneGeometry& geometry) {
  if (geometry.facet_polygons.size() != facets.size()) {
    throw std::invalid_argument("make_stone_faces: geometry does not belong to these facets");
  }
  StoneFaces stone;
  stone.vertices_in_stone = geometry.vertices_in_stone;
  stone.face_of_facet.assign(facets.size(), -1);
  std::map<std::pair<int, int>, std::pair<int, int>> facets_of_edge;
  for (const auto& edge : geometry.edges) {
    facets_of_edge[std::minmax(edge.vertex_a, edge.vertex_b)] = {edge.facet_left, edge.facet_right};
  }
  for (size_t i = 0; i < facets.size(); ++i) {
    const auto& polygon = geometry.facet_polygons[i];
    if (polygon.empty()) continue;
    StoneFaces::Face face;
    face.facet = static_cast<int>(i);
    face.normal_in_stone = facets[i].normal_in_stone;
    face.distance_mm = facets[i].distance_mm;
    face.polygon = polygon;
    for (size_t k = 0; k < polygon.size(); ++k) {
      const auto found =
          facets_of_edge.find(std::minmax(polygon[k], polygon[(k + 1) % polygon.size()]));
      if (found == facets_of_edge.end()) {
        throw std::invalid_argument("make_stone_faces: facet side without an edge");
      }
      const auto [left, right] = found->second;
      face.neighbour.push_back(left == face.facet ? right : left);
    }
    stone.face_of_facet[i] = static_cast<int>(stone.faces.size());
    stone.faces.push_back(std::move(face));
  }
  return stone;
}

Beam make_beam(const Eigen::Vector3d& direction, const Eigen::Vector3d& origin_in_stone,
               ConvexPolygon2 cross_section_mm) {
  Beam beam;
  beam.direction_in_stone = direction.normalized();
  beam.origin_in_stone = origin_in_stone;
  beam.u_in_stone = beam.direction_in_stone.unitOrthogonal();
  beam.w_in_stone = beam.direction_in_stone.cross(beam.u_in_stone);
  beam.cross_section_mm = std::move(cross_section_mm);
  return beam;
}

Eigen::Vector3d beam_point_in_stone(const Beam& beam, const Eigen::Vector2d& point_mm) {
  return beam.origin_in_stone + point_mm.x() * beam.u_in_stone + point_mm.y() * beam.w_in_stone;
}

Eigen::Vector2d beam_coordinates_mm(const Beam& beam, const Eigen::Vector3d& point_in_stone) {
  const Eigen::Vector3d offset = point_in_stone - beam.origin_in_stone;
  return {beam.u_in_stone.dot(offset), beam.w_in_stone.dot(offset)};
}

std::vector<ProjectedFacet> project_facets(const StoneFaces& stone, const Beam& beam,
                                           BeamStart start) {
  const std::vector<Eigen::Vector2d> corners = projected_corners(stone, beam);
  std::vector<ProjectedFacet> out;
  for (const ReachingFacet& facet : reaching_facets(stone, beam, start, corners))
    out.push_back(outline(facet, corners));
  return out;
}

BeamSplit split_beam_from_outside(const StoneFaces& stone, const Beam& beam,
                                  const SplitOptions& options) {
  check_beam(beam, options.source);
  return split(stone, beam, BeamStart::outside_stone, nullptr, options);
}

BeamSplit split_beam_inside(const StoneFaces& stone, const Beam& beam, int start_facet,
                            const SplitOptions& options) {
  check_beam(beam, options.source);
  const StoneFaces::Face* start_face = nullptr;
  if (start_facet != -1) {
    start_face = face_of(stone, start_facet);
    if (!start_face) {
      throw InputError(
          located(options.source, "start facet",
                  "#" + std::to_string(start_facet) + " is not a facet bounding the stone"));
    }
    if (!(start_face->normal_in_stone.dot(beam.direction_in_stone) < 0.0)) {
      throw InputError(located(options.source, "start facet",
                               "#" + std::to_string(start_facet) +
                                   " does not face against the beam (an inside beam leaving it "
                                   "must travel into the stone)"));
    }
  }
  return split(stone, beam, BeamStart::inside_stone, start_face, options);
}

}  // namespace facetlab::forward
