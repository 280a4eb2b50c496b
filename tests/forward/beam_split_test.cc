#include "forward/beam_split.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "util/error.h"
// Reference for areas: CGAL, exactly (tests/forward/exact_polygons.h).
#include "tests/forward/exact_polygons.h"
#include "tests/forward/test_stones.h"

namespace facetlab::forward {
namespace {

using test::cube;
using test::exact_area;
using test::exact_convex_hull;
using test::exact_intersection_area;
using test::octahedron;

// Worst errors go into the test XML (--gtest_output=xml) in full precision.
std::string scientific(double value) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << value;
  return out.str();
}

// The silhouette computed independently of the split: the exact convex hull of all stone
// vertices projected along d (projection written out here, not the library's).
std::vector<Eigen::Vector2d> silhouette(const StoneGeometry& geometry, const Beam& beam) {
  std::vector<Eigen::Vector2d> points;
  for (const auto& v : geometry.vertices_in_stone) {
    const Eigen::Vector3d r = v - beam.origin_in_stone;
    points.emplace_back(r.dot(beam.u_in_stone), r.dot(beam.w_in_stone));
  }
  return exact_convex_hull(points);
}

Facet facet(const std::string& name, const Eigen::Vector3d& normal, double distance_mm) {
  return {name, "side", normal.normalized(), distance_mm};
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> gauss;
  for (;;) {
    const Eigen::Vector3d v(gauss(rng), gauss(rng), gauss(rng));
    if (v.norm() > 1e-3) return v.normalized();
  }
}

double stone_scale(const StoneGeometry& geometry) {
  double r = 0.0;
  for (const auto& v : geometry.vertices_in_stone) r = std::max(r, v.norm());
  return r;
}

// Random convex stone: random unit normals, distances in [0.8, 1.2] mm; redrawn until the
// planes bound a solid.
std::vector<Facet> random_stone(std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> distance(0.8, 1.2);
  for (;;) {
    std::vector<Facet> f;
    for (int k = 0; k < count; ++k) {
      f.push_back(facet("f" + std::to_string(k), random_unit(rng), distance(rng)));
    }
    try {
      // Kept within 2.5 mm of the centre so that a 6 mm square beam covers it.
      if (stone_scale(compute_geometry(f, "random")) < 2.5) return f;
    } catch (const InputError&) {
    }
  }
}

struct TestStone {
  std::vector<Facet> facets;
  StoneGeometry geometry;
  StoneFaces faces;
};

TestStone prepare(std::vector<Facet> facets) {
  TestStone s;
  s.geometry = compute_geometry(facets, "test");
  s.faces = make_stone_faces(facets, s.geometry);
  s.facets = std::move(facets);
  return s;
}

// A beam with an explicit (u, w) frame, w = d x u.
Beam framed_beam(const Eigen::Vector3d& d, const Eigen::Vector3d& u, const Eigen::Vector3d& origin,
                 std::vector<Eigen::Vector2d> section) {
  Beam beam;
  beam.direction_in_stone = d;
  beam.u_in_stone = u;
  beam.w_in_stone = d.cross(u);
  beam.origin_in_stone = origin;
  beam.cross_section_mm = labelled_polygon(std::move(section));
  return beam;
}

std::vector<Eigen::Vector2d> rectangle(double x0, double x1, double y0, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Random convex polygon: points at >= 0.1 rad spaced sorted angles on a rotated ellipse.
std::vector<Eigen::Vector2d> random_convex(std::mt19937_64& rng, const Eigen::Vector2d& center,
                                           double size) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = 3 + static_cast<int>(unit(rng) * 8);
  std::vector<double> angle;
  while (static_cast<int>(angle.size()) < n) {
    const double t = 2 * M_PI * unit(rng);
    if (std::all_of(angle.begin(), angle.end(),
                    [&](double a) { return std::abs(std::remainder(a - t, 2 * M_PI)) > 0.1; })) {
      angle.push_back(t);
    }
  }
  std::sort(angle.begin(), angle.end());
  const double a = size * (0.3 + unit(rng)), b = size * (0.3 + unit(rng)),
               rot = 2 * M_PI * unit(rng);
  std::vector<Eigen::Vector2d> v;
  for (double t : angle) {
    const Eigen::Vector2d e(a * std::cos(t), b * std::sin(t));
    v.push_back(center + Eigen::Rotation2Dd(rot) * e);
  }
  return v;
}

double min_side_distance(const ConvexPolygon2& p, const Eigen::Vector2d& point) {
  double least = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < p.vertices.size(); ++k) {
    const Eigen::Vector2d a = p.vertices[k], b = p.vertices[(k + 1) % p.vertices.size()];
    const Eigen::Vector2d e = b - a, r = point - a;
    least = std::min(least, (e.x() * r.y() - e.y() * r.x()) / e.norm());
  }
  return least;  // > 0 strictly inside (counter-clockwise polygon)
}

// The first facet a ray meets, by brute force over all planes of the convex solid: it
// enters at the largest parameter among the planes it approaches (n . d < 0) and leaves at
// the smallest among those it recedes from. `clear` is false when the answer is within
// `margin` of changing (ray near an edge, or grazing the solid).
struct RayAnswer {
  int facet = -1;  // -1: missed
  bool clear = false;
  double t_enter = 0.0, t_leave = 0.0;
};

RayAnswer trace_ray(const std::vector<Facet>& facets, const Eigen::Vector3d& p,
                    const Eigen::Vector3d& d, bool from_inside, double margin) {
  RayAnswer answer;
  double enter = -INFINITY, second_enter = -INFINITY, leave = INFINITY, second_leave = INFINITY;
  int enter_facet = -1, leave_facet = -1;
  bool parallel_outside = false;
  for (size_t i = 0; i < facets.size(); ++i) {
    const double nd = facets[i].normal_in_stone.dot(d);
    const double gap = facets[i].distance_mm - facets[i].normal_in_stone.dot(p);
    if (nd < 0) {
      const double t = gap / nd;
      if (t > enter) {
        second_enter = enter;
        enter = t;
        enter_facet = static_cast<int>(i);
      } else {
        second_enter = std::max(second_enter, t);
      }
    } else if (nd > 0) {
      const double t = gap / nd;
      if (t < leave) {
        second_leave = leave;
        leave = t;
        leave_facet = static_cast<int>(i);
      } else {
        second_leave = std::min(second_leave, t);
      }
    } else if (gap < 0) {
      parallel_outside = true;
    }
  }
  answer.t_enter = enter;
  answer.t_leave = leave;
  const bool through = !parallel_outside && enter < leave;
  if (from_inside) {
    answer.facet = leave_facet;
    answer.clear = second_leave - leave > margin;
  } else {
    answer.facet = through ? enter_facet : -1;
    answer.clear = std::abs(leave - enter) > margin && (!through || enter - second_enter > margin);
  }
  return answer;
}

// Sample points in the beam; each must lie strictly inside the piece of the facet its ray
// meets first and inside no other piece. Returns how many points gave a clear verdict.
int check_by_rays(const TestStone& stone, const Beam& beam, const BeamSplit& split,
                  bool from_inside, int samples, std::mt19937_64& rng) {
  const auto& section = beam.cross_section_mm;
  Eigen::Vector2d low = section.vertices[0], high = section.vertices[0];
  for (const auto& v : section.vertices) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  const double margin = 1e-9 * (high - low).norm();
  std::uniform_real_distribution<double> ux(low.x(), high.x()), uy(low.y(), high.y());
  int decided = 0;
  for (int s = 0; s < samples; ++s) {
    Eigen::Vector2d q(ux(rng), uy(rng));
    if (min_side_distance(section, q) <= margin) continue;
    const Eigen::Vector3d p =
        beam.origin_in_stone + q.x() * beam.u_in_stone + q.y() * beam.w_in_stone;
    const RayAnswer ray = trace_ray(stone.facets, p, beam.direction_in_stone, from_inside, margin);
    if (!ray.clear) continue;
    int containing = 0;
    for (const auto& piece : split.pieces) {
      const double inside = min_side_distance(piece.cross_section_mm, q);
      if (piece.facet == ray.facet) {
        EXPECT_GT(inside, -margin)
            << "point " << q.transpose() << " outside its facet's piece " << piece.facet;
      } else {
        EXPECT_LT(inside, margin) << "point " << q.transpose() << " in the piece of facet "
                                  << piece.facet << " but its ray meets " << ray.facet;
      }
      containing += inside > margin;
    }
    if (ray.facet >= 0) {
      const bool has_piece =
          std::any_of(split.pieces.begin(), split.pieces.end(),
                      [&](const auto& piece) { return piece.facet == ray.facet; });
      EXPECT_TRUE(has_piece) << "facet " << ray.facet << " is hit but has no piece";
    }
    EXPECT_LE(containing, 1);
    ++decided;
  }
  return decided;
}

double total_piece_area(const BeamSplit& split) {
  double sum = 0.0;
  for (const auto& piece : split.pieces) sum += piece.area_mm2;
  return sum;
}

// Hit points lie on their facet's plane and on the solid; they project back onto their
// cross-section vertex; path lengths are the chord (inside) or the distance from the
// cross-section plane (outside) found by brute force.
void check_hit_points(const TestStone& stone, const Beam& beam, const BeamSplit& split,
                      bool from_inside, double tolerance) {
  for (const auto& piece : split.pieces) {
    const Facet& f = stone.facets[piece.facet];
    ASSERT_EQ(piece.hit_points_in_stone.size(), piece.cross_section_mm.vertices.size());
    ASSERT_EQ(piece.path_mm.size(), piece.cross_section_mm.vertices.size());
    EXPECT_NEAR(piece.area_mm2, area(piece.cross_section_mm), 1e-15 * piece.area_mm2);
    for (size_t k = 0; k < piece.hit_points_in_stone.size(); ++k) {
      const Eigen::Vector3d& x = piece.hit_points_in_stone[k];
      EXPECT_NEAR(f.normal_in_stone.dot(x), f.distance_mm, tolerance);
      for (const auto& other : stone.facets) {
        EXPECT_LE(other.normal_in_stone.dot(x), other.distance_mm + tolerance);
      }
      const Eigen::Vector2d q = piece.cross_section_mm.vertices[k];
      const Eigen::Vector3d p =
          beam.origin_in_stone + q.x() * beam.u_in_stone + q.y() * beam.w_in_stone;
      EXPECT_NEAR((x - p).cross(beam.direction_in_stone).norm(), 0.0, tolerance);
      const RayAnswer ray = trace_ray(stone.facets, p, beam.direction_in_stone, from_inside, 0.0);
      const double expected = from_inside ? ray.t_leave - ray.t_enter : ray.t_enter;
      EXPECT_NEAR(piece.path_mm[k], expected, tolerance);
    }
  }
}

// Each side either lies on a side of the beam's outline and keeps that side's label, or it
// lies on the shadow of the stone edge its label names (between the piece's facet and a
// neighbour).
void check_side_labels(const TestStone& stone, const Beam& beam, const BeamSplit& split,
                       double tolerance) {
  const auto project = [&](const Eigen::Vector3d& v) {
    const Eigen::Vector3d r = v - beam.origin_in_stone;
    return Eigen::Vector2d(r.dot(beam.u_in_stone), r.dot(beam.w_in_stone));
  };
  const auto distance_to_line = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                   const Eigen::Vector2d& p) {
    const Eigen::Vector2d e = b - a, r = p - a;
    return std::abs(e.x() * r.y() - e.y() * r.x()) / e.norm();
  };
  const auto& outline = beam.cross_section_mm.vertices;
  for (const auto& piece : split.pieces) {
    const auto& v = piece.cross_section_mm.vertices;
    for (size_t k = 0; k < v.size(); ++k) {
      const Eigen::Vector2d a = v[k], b = v[(k + 1) % v.size()];
      const SideLabel label = piece.cross_section_mm.side_labels[k];
      bool on_outline = false;
      for (size_t j = 0; j < outline.size() && !on_outline; ++j) {
        const Eigen::Vector2d o0 = outline[j], o1 = outline[(j + 1) % outline.size()];
        on_outline = label == beam.cross_section_mm.side_labels[j] &&
                     distance_to_line(o0, o1, a) <= tolerance &&
                     distance_to_line(o0, o1, b) <= tolerance;
      }
      if (on_outline) continue;
      EXPECT_TRUE(label.is_stone_edge())
          << "unlabelled side off the beam outline, facet " << piece.facet;
      if (label.is_stone_edge()) {
        EXPECT_TRUE(label.facet_a == piece.facet || label.facet_b == piece.facet);
        const auto edge = std::find_if(
            stone.geometry.edges.begin(), stone.geometry.edges.end(), [&](const PolyhedronEdge& e) {
              return SideLabel::stone_edge(e.facet_left, e.facet_right) == label;
            });
        ASSERT_NE(edge, stone.geometry.edges.end());
        const Eigen::Vector2d e0 = project(stone.geometry.vertices_in_stone[edge->vertex_a]);
        const Eigen::Vector2d e1 = project(stone.geometry.vertices_in_stone[edge->vertex_b]);
        EXPECT_LE(distance_to_line(e0, e1, a), tolerance);
        EXPECT_LE(distance_to_line(e0, e1, b), tolerance);
      }
    }
  }
}

TEST(BeamSplitCube, AxisBeamWithItsSidesOnCubeEdges) {
  const TestStone cube_stone = prepare(cube(1.0));
  // Along -z; u = x, w = d x u = -y: 2D (a, b) is 3D (a, -b) in the plane z = 5.
  const Eigen::Vector3d d(0, 0, -1);
  const Beam beam = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rectangle(0, 2, -1, 1));
  const BeamSplit split = split_beam_from_outside(cube_stone.faces, beam);
  // Only +z (index 4) faces the beam; the sides have n . d = 0 exactly and are skipped.
  ASSERT_EQ(split.pieces.size(), 1u);
  const BeamPiece& piece = split.pieces[0];
  EXPECT_EQ(piece.facet, 4);
  EXPECT_DOUBLE_EQ(piece.area_mm2, 2.0);  // [0, 1] x [-1, 1]
  EXPECT_DOUBLE_EQ(split.missed_area_mm2, 2.0);
  EXPECT_EQ(split.sliver_area_mm2, 0.0);
  ASSERT_EQ(piece.cross_section_mm.vertices.size(), 4u);  // no duplicate at the cube corners
  for (size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = piece.cross_section_mm.vertices[k];
    const Eigen::Vector2d b = piece.cross_section_mm.vertices[(k + 1) % 4];
    // The side x = 1 is the shadow of the edge +z/+x; the sides on b = +-1 run along the
    // cube's edges and along the beam's outline at once: they keep the beam's label.
    const SideLabel expected =
        a.x() == 1 && b.x() == 1 ? SideLabel::stone_edge(4, 0) : SideLabel::none();
    EXPECT_EQ(piece.cross_section_mm.side_labels[k], expected)
        << a.transpose() << " -> " << b.transpose();
    EXPECT_DOUBLE_EQ(piece.hit_points_in_stone[k].z(), 1.0);
    EXPECT_DOUBLE_EQ(piece.path_mm[k], 4.0);  // from z = 5 down to z = 1
  }
  // The beam exactly the cube's shadow: everything hits, nothing is missed.
  const Beam exact = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rectangle(-1, 1, -1, 1));
  const BeamSplit whole = split_beam_from_outside(cube_stone.faces, exact);
  ASSERT_EQ(whole.pieces.size(), 1u);
  EXPECT_EQ(whole.pieces[0].cross_section_mm.vertices, exact.cross_section_mm.vertices);
  EXPECT_EQ(whole.missed_area_mm2, 0.0);
}

TEST(BeamSplitCube, DiagonalBeamLabelsTheVisibleEdges) {
  const TestStone cube_stone = prepare(cube(1.0));
  const Eigen::Vector3d d = -Eigen::Vector3d(1, 1, 1).normalized();
  const Beam beam = make_beam(d, {3, 3, 3}, labelled_polygon(rectangle(-3, 3, -3, 3)));
  const BeamSplit split = split_beam_from_outside(cube_stone.faces, beam);
  // +x, +y, +z (indices 0, 2, 4) face the beam; each shadow is a rhombus of area
  // face area x |n . d| = 4 / sqrt3, and the hexagonal silhouette is 4 sqrt3.
  ASSERT_EQ(split.pieces.size(), 3u);
  std::map<int, std::set<std::pair<int, int>>> labels;
  for (const auto& piece : split.pieces) {
    EXPECT_NEAR(piece.area_mm2, 4 / std::sqrt(3.0), 1e-14);
    EXPECT_EQ(piece.cross_section_mm.vertices.size(), 4u);
    for (const auto& l : piece.cross_section_mm.side_labels)
      labels[piece.facet].insert({l.facet_a, l.facet_b});
  }
  EXPECT_NEAR(split.missed_area_mm2, 36 - 4 * std::sqrt(3.0), 1e-13);
  // Each visible face is bounded by its two visible neighbours (internal sides) and the two
  // hidden ones (silhouette sides): +x (0) by +y (2), +z (4), -y (3), -z (5).
  EXPECT_EQ(labels[0], (std::set<std::pair<int, int>>{{0, 2}, {0, 4}, {0, 3}, {0, 5}}));
  EXPECT_EQ(labels[2], (std::set<std::pair<int, int>>{{0, 2}, {2, 4}, {1, 2}, {2, 5}}));
  EXPECT_EQ(labels[4], (std::set<std::pair<int, int>>{{0, 4}, {2, 4}, {1, 4}, {3, 4}}));
  check_side_labels(cube_stone, beam, split, 1e-13);
  check_hit_points(cube_stone, beam, split, false, 1e-13);
}

TEST(BeamSplitCube, BeamCornerOnTheSharedStoneVertex) {
  const TestStone cube_stone = prepare(cube(1.0));
  const Eigen::Vector3d d = -Eigen::Vector3d(1, 1, 1).normalized();
  Beam beam = make_beam(d, {3, 3, 3}, {});
  // The corner (1, 1, 1) projects to the hexagon's centre, where all three faces meet.
  const Eigen::Vector2d center = beam_coordinates_mm(beam, {1, 1, 1});
  // A wedge of 127 degrees at the centre: wider than one face's 120, so it spans >= 2 faces.
  beam.cross_section_mm = labelled_polygon(
      {center, center + Eigen::Vector2d(0.5, 0.0), center + Eigen::Vector2d(-0.3, 0.4)});
  const BeamSplit split = split_beam_from_outside(cube_stone.faces, beam);
  // The triangle lies within the silhouette (circumradius 2 sqrt(2/3) ~ 1.63 around centre).
  EXPECT_NEAR(total_piece_area(split), 0.5 * (0.5 * 0.4), 1e-15);  // |cross| / 2
  EXPECT_LE(split.missed_area_mm2, 1e-15);
  int pieces_with_the_corner = 0;
  for (const auto& piece : split.pieces) {
    pieces_with_the_corner += std::count(piece.cross_section_mm.vertices.begin(),
                                         piece.cross_section_mm.vertices.end(), center) > 0;
  }
  EXPECT_GE(pieces_with_the_corner, 2);
  check_side_labels(cube_stone, beam, split, 1e-14);
  std::mt19937_64 rng(3);
  EXPECT_GT(check_by_rays(cube_stone, beam, split, false, 4000, rng),
            1000);  // triangle: half its box
}

TEST(BeamSplitOctahedron, BeamSideThroughTheApex) {
  const TestStone octa = prepare(octahedron(1.0));
  // Along -z, 2D (a, b) = 3D (a, -b). The four upper facets (0, 2, 4, 6) project onto the
  // triangles of the diamond |x| + |y| <= 1 around the apex (0, 0, 1).
  const Eigen::Vector3d d(0, 0, -1);
  const Beam beam = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rectangle(0, 1, -0.5, 0.5));
  const BeamSplit split = split_beam_from_outside(octa.faces, beam);
  // The beam's left side x = 0 runs through the apex along the shadow of edges 0/4 and 2/6.
  // Per quadrant: {0 <= x, 0 <= |y| <= 1/2, x + |y| <= 1}, area int_0^1/2 (1 - y) dy = 3/8.
  ASSERT_EQ(split.pieces.size(), 2u);
  std::set<int> facets;
  for (const auto& piece : split.pieces) {
    facets.insert(piece.facet);
    EXPECT_DOUBLE_EQ(piece.area_mm2, 0.375);
  }
  EXPECT_EQ(facets, (std::set<int>{0, 2}));  // (+,+,+) and (+,-,+)
  EXPECT_DOUBLE_EQ(split.missed_area_mm2, 0.25);
  EXPECT_EQ(split.sliver_area_mm2, 0.0);  // the x < 0 facets touch the beam only along x = 0
  for (const auto& piece : split.pieces) {
    std::set<std::pair<int, int>> labels;
    for (const auto& l : piece.cross_section_mm.side_labels) labels.insert({l.facet_a, l.facet_b});
    // x = 0 keeps the beam's label, y = 0 is the edge 0/2, x + |y| = 1 the edge to the facet
    // below (0/1 or 2/3); the other beam sides (x = 1 is beyond the diamond, b = +-1/2) too.
    const int f = piece.facet;
    EXPECT_EQ(labels, (std::set<std::pair<int, int>>{{-1, -1}, {0, 2}, {f, f + 1}}));
  }
  check_side_labels(octa, beam, split, 1e-14);

  // Rotated by 30 degrees about the apex's shadow: a side still passes through the apex,
  // now across the facets rather than along an edge.
  const Eigen::Rotation2Dd turn(M_PI / 6);
  std::vector<Eigen::Vector2d> rotated;
  for (const auto& v : rectangle(0, 0.8, -0.4, 0.4)) rotated.push_back(turn * v);
  const Beam tilted = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rotated);
  const BeamSplit tilted_split = split_beam_from_outside(octa.faces, tilted);
  const double inside = exact_intersection_area(rotated, silhouette(octa.geometry, tilted));
  EXPECT_NEAR(total_piece_area(tilted_split) + tilted_split.sliver_area_mm2, inside, 1e-15);
  EXPECT_NEAR(tilted_split.missed_area_mm2, 0.64 - inside, 1e-15);
  std::mt19937_64 rng(9);
  EXPECT_GT(check_by_rays(octa, tilted, tilted_split, false, 4000, rng), 1500);  // ~55% of its box
  check_side_labels(octa, tilted, tilted_split, 1e-14);
}

TEST(BeamSplitGrazing, NearlyEdgeOnFacetBecomesASliver) {
  const TestStone cube_stone = prepare(cube(1.0));
  // d = (0, sin e, -cos e): +z faces the beam, and -y (index 3) grazes it with n . d =
  // -sin e. Its shadow is a 2 x 2 sin e rectangle: area 4 sin e; +z's is 4 cos e.
  for (double e : {1e-6, 1e-12, 1e-15}) {
    const Eigen::Vector3d d(0, std::sin(e), -std::cos(e));
    const Beam beam = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rectangle(-2, 2, -2, 2));
    const BeamSplit split = split_beam_from_outside(cube_stone.faces, beam);
    const double grazing = 4 * std::sin(e), top = 4 * std::cos(e);
    double top_area = 0.0, grazing_area = 0.0;
    for (const auto& piece : split.pieces) {
      (piece.facet == 4 ? top_area : grazing_area) += piece.area_mm2;
      EXPECT_TRUE(piece.facet == 4 || piece.facet == 3);
    }
    EXPECT_NEAR(top_area, top, 1e-14) << "e = " << e;
    if (e == 1e-6) {
      // Above the sliver limit (1e-12 x 16 mm^2): a piece of its own.
      EXPECT_NEAR(grazing_area, grazing, 1e-9 * grazing);
      EXPECT_EQ(split.sliver_area_mm2, 0.0);
      check_hit_points(cube_stone, beam, split, false, 1e-9);
    } else if (e == 1e-12) {
      // Below the sliver limit, but 2e-12 wide, above the clip tolerance (1e-13 x 4 sqrt2):
      // dropped and reported as sliver area.
      EXPECT_EQ(grazing_area, 0.0);
      EXPECT_NEAR(split.sliver_area_mm2, grazing, 1e-3 * grazing);
    } else {
      // Narrower than the clip tolerance: it vanishes in clipping, into the missed area.
      EXPECT_EQ(grazing_area, 0.0);
      EXPECT_LE(split.sliver_area_mm2, grazing * 1.001);
    }
    // Closed form of what passes beside the cube: beam 16 minus both shadows.
    EXPECT_NEAR(split.missed_area_mm2, 16 - top - grazing, 1e-13) << "e = " << e;
  }
}

TEST(BeamSplitRandom, AreasMatchTheIndependentSilhouette) {
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<int> facet_count(8, 60);
  std::uniform_real_distribution<double> offset(-1.0, 1.0);
  double worst_missed = 0.0, worst_silhouette = 0.0;
  for (int s = 0; s < 25; ++s) {
    const TestStone stone = prepare(random_stone(rng, facet_count(rng)));
    for (int b = 0; b < 6; ++b) {
      const Eigen::Vector3d d = random_unit(rng);
      // b == 0: a beam covering the whole stone; else random beams partly on it.
      const std::vector<Eigen::Vector2d> section =
          b == 0 ? rectangle(-3, 3, -3, 3)
                 : random_convex(rng, Eigen::Vector2d(offset(rng), offset(rng)), 0.8);
      const Beam beam = make_beam(d, -5.0 * d, labelled_polygon(section));
      const BeamSplit split = split_beam_from_outside(stone.faces, beam);
      const std::vector<Eigen::Vector2d> hull = silhouette(stone.geometry, beam);
      const double hull_area = exact_area(hull);

      // The projected front facets tile the silhouette: their areas add up to the hull's,
      // each equal to facet area x |n . d| (projection of a plane figure).
      double projected_sum = 0.0;
      for (const auto& p : project_facets(stone.faces, beam, BeamStart::outside_stone)) {
        projected_sum += area(p.polygon_mm);
        const double expected = stone.geometry.facet_area_mm2[p.facet] *
                                std::abs(stone.facets[p.facet].normal_in_stone.dot(d));
        EXPECT_NEAR(area(p.polygon_mm), expected, 1e-12 * hull_area);
      }
      double back_sum = 0.0;
      for (const auto& p : project_facets(stone.faces, beam, BeamStart::inside_stone)) {
        back_sum += area(p.polygon_mm);
      }
      worst_silhouette =
          std::max(worst_silhouette, std::abs(projected_sum - hull_area) / hull_area);
      EXPECT_NEAR(projected_sum, hull_area, 1e-12 * hull_area);
      EXPECT_NEAR(back_sum, hull_area, 1e-12 * hull_area);

      // Pieces + slivers = beam inside the silhouette, computed exactly by CGAL.
      const double beam_area = area(beam.cross_section_mm);
      const double on_stone = exact_intersection_area(section, hull);
      EXPECT_DOUBLE_EQ(split.beam_area_mm2, beam_area);
      EXPECT_NEAR(total_piece_area(split) + split.sliver_area_mm2, on_stone, 1e-12 * beam_area);
      EXPECT_NEAR(split.missed_area_mm2, beam_area - on_stone, 1e-12 * beam_area);
      EXPECT_GE(split.missed_area_mm2, 0.0);
      worst_missed = std::max(worst_missed,
                              std::abs(split.missed_area_mm2 - (beam_area - on_stone)) / beam_area);
      if (b == 0) {
        EXPECT_NEAR(on_stone, hull_area, 1e-15 * hull_area);
      }

      check_side_labels(stone, beam, split, 1e-12);
      check_hit_points(stone, beam, split, false, 1e-10);
    }
  }
  RecordProperty("worst_missed_relative", scientific(worst_missed));
  RecordProperty("worst_silhouette_relative", scientific(worst_silhouette));
}

TEST(BeamSplitRandom, PiecesNeitherOverlapNorLeaveGaps) {
  std::mt19937_64 rng(7);
  for (int s = 0; s < 6; ++s) {
    const TestStone stone = prepare(random_stone(rng, 30));
    const Eigen::Vector3d d = random_unit(rng);
    const Beam beam = make_beam(d, -5.0 * d, labelled_polygon(rectangle(-3, 3, -3, 3)));
    const BeamSplit split = split_beam_from_outside(stone.faces, beam);
    // Overlap: exact pairwise intersection areas of the pieces (they share sides only).
    double overlap = 0.0;
    for (size_t i = 0; i < split.pieces.size(); ++i) {
      for (size_t j = i + 1; j < split.pieces.size(); ++j) {
        overlap += exact_intersection_area(split.pieces[i].cross_section_mm.vertices,
                                           split.pieces[j].cross_section_mm.vertices);
      }
    }
    EXPECT_LE(overlap, 1e-13 * split.beam_area_mm2) << "stone " << s;
    // Gaps: the pieces must cover the silhouette; with no overlap that is their area sum.
    const double hull_area = exact_area(silhouette(stone.geometry, beam));
    EXPECT_NEAR(total_piece_area(split) + split.sliver_area_mm2, hull_area, 1e-12 * hull_area);
    EXPECT_GT(check_by_rays(stone, beam, split, false, 3000, rng), 500);
  }
}

TEST(BeamSplitRandom, RaysMeetThePieceOfTheirFacet) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> offset(-0.7, 0.7);
  int decided = 0;
  for (int s = 0; s < 10; ++s) {
    const TestStone stone = prepare(random_stone(rng, 57));
    for (int b = 0; b < 3; ++b) {
      const Eigen::Vector3d d = random_unit(rng);
      const Beam beam = make_beam(
          d, -5.0 * d,
          labelled_polygon(random_convex(rng, Eigen::Vector2d(offset(rng), offset(rng)), 0.8)));
      const BeamSplit split = split_beam_from_outside(stone.faces, beam);
      decided += check_by_rays(stone, beam, split, false, 1000, rng);
    }
  }
  EXPECT_GT(decided, 10000);  // most samples fall clear of piece boundaries
}

// The split by its definition, from the public primitives: every reaching facet's
// projection (project_facets), the clip tolerance the largest default_tolerance of the
// beam with any of them (or with itself), the beam clipped against each in facet order,
// pieces below the sliver limit counted as slivers. The split itself skips the facets
// whose box lies apart from the beam's before building their outlines; that must change
// nothing, to the bit.
BeamSplit split_by_definition(const StoneFaces& stone, const Beam& beam, BeamStart start) {
  const std::vector<ProjectedFacet> projected = project_facets(stone, beam, start);
  ClipTolerance tolerance = default_tolerance(beam.cross_section_mm, beam.cross_section_mm);
  for (const ProjectedFacet& p : projected)
    tolerance.length =
        std::max(tolerance.length, default_tolerance(beam.cross_section_mm, p.polygon_mm).length);
  tolerance.min_area = 0.0;
  BeamSplit split;
  split.beam_area_mm2 = area(beam.cross_section_mm);
  const double sliver_limit = kSliverAreaFraction * split.beam_area_mm2;
  for (const ProjectedFacet& p : projected) {
    ConvexPolygon2 section = intersect(beam.cross_section_mm, p.polygon_mm, tolerance);
    if (section.empty()) continue;
    const double piece_area = area(section);
    if (piece_area < sliver_limit) {
      split.sliver_area_mm2 += piece_area;
      continue;
    }
    BeamPiece piece;
    piece.facet = p.facet;
    piece.area_mm2 = piece_area;
    piece.cross_section_mm = std::move(section);
    split.pieces.push_back(std::move(piece));
  }
  return split;
}

void expect_split_by_definition(const StoneFaces& stone, const Beam& beam, const BeamSplit& split,
                                BeamStart start) {
  const BeamSplit reference = split_by_definition(stone, beam, start);
  ASSERT_EQ(split.pieces.size(), reference.pieces.size());
  EXPECT_EQ(split.sliver_area_mm2, reference.sliver_area_mm2);
  for (std::size_t i = 0; i < split.pieces.size(); ++i) {
    EXPECT_EQ(split.pieces[i].facet, reference.pieces[i].facet);
    EXPECT_EQ(split.pieces[i].area_mm2, reference.pieces[i].area_mm2);
    EXPECT_EQ(split.pieces[i].cross_section_mm.vertices,
              reference.pieces[i].cross_section_mm.vertices);
  }
}

// Small beams all over random stones, from outside and inside, many of them touching a
// facet by a hair; and beams with a corner a little outside a facet's projected side, by
// between the beam's own tolerance and the split's (which counts the facets' larger
// coordinates): kept as on the side with the split's tolerance, cut with the beam's.
TEST(BeamSplitRandom, SplitIsTheBeamClippedByEveryReachingFacet) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> offset(-1.6, 1.6), unit(0.0, 1.0);
  int pieces = 0, near_side_beams = 0;
  for (int s = 0; s < 12; ++s) {
    const TestStone stone = prepare(random_stone(rng, 57));
    for (int b = 0; b < 40; ++b) {
      const Eigen::Vector3d d = random_unit(rng);
      const double size = b % 2 == 0 ? 0.02 : 0.3;
      const Beam beam = make_beam(
          d, -5.0 * d,
          labelled_polygon(random_convex(rng, Eigen::Vector2d(offset(rng), offset(rng)), size)));
      const BeamSplit from_outside = split_beam_from_outside(stone.faces, beam);
      expect_split_by_definition(stone.faces, beam, from_outside, BeamStart::outside_stone);
      const BeamSplit inside = split_beam_inside(stone.faces, beam, -1);
      expect_split_by_definition(stone.faces, beam, inside, BeamStart::inside_stone);
      pieces += static_cast<int>(from_outside.pieces.size() + inside.pieces.size());
    }
    // A triangle of 1e-3 mm whose corner lies 1.5e-13 x its own scale outside the middle
    // of a projected side of a front facet.
    const Eigen::Vector3d d = random_unit(rng);
    const Beam probe = make_beam(d, -5.0 * d, labelled_polygon(rectangle(-1, 1, -1, 1)));
    for (const ProjectedFacet& p : project_facets(stone.faces, probe, BeamStart::outside_stone)) {
      const std::vector<Eigen::Vector2d>& v = p.polygon_mm.vertices;
      const Eigen::Vector2d a = v[0], c = v[1], middle = 0.5 * (a + c);
      const Eigen::Vector2d along = (c - a).normalized();
      const Eigen::Vector2d outward(along.y(), -along.x());  // the facet lies to the left
      const double scale = middle.cwiseAbs().maxCoeff();
      const Eigen::Vector2d corner = middle + 1.5 * kClipLengthRelative * scale * outward;
      const std::vector<Eigen::Vector2d> triangle = {corner, corner + 1e-3 * (-outward + along),
                                                     corner + 1e-3 * (-outward - along)};
      if (signed_area(triangle) <= 0.0) continue;
      const Beam beam = make_beam(d, -5.0 * d, labelled_polygon(triangle));
      expect_split_by_definition(stone.faces, beam, split_beam_from_outside(stone.faces, beam),
                                 BeamStart::outside_stone);
      ++near_side_beams;
    }
  }
  EXPECT_GT(pieces, 500);
  EXPECT_GT(near_side_beams, 100);
}

TEST(BeamSplitInside, BeamLeavingAFacetReachesTheBackFacets) {
  std::mt19937_64 rng(5);
  for (int s = 0; s < 15; ++s) {
    const TestStone stone = prepare(random_stone(rng, 40));
    const Eigen::Vector3d d = random_unit(rng);
    // Start on the facet that faces the beam most squarely (n . d most negative): the beam
    // that entered through it has exactly its shadow as cross-section.
    int start = -1;
    for (const auto& face : stone.faces.faces) {
      if (start < 0 || face.normal_in_stone.dot(d) < stone.facets[start].normal_in_stone.dot(d)) {
        start = face.facet;
      }
    }
    const Facet& start_facet = stone.facets[start];
    const Eigen::Vector3d origin = start_facet.distance_mm * start_facet.normal_in_stone;
    Beam beam = make_beam(d, origin, {});
    for (const auto& p : project_facets(stone.faces, beam, BeamStart::outside_stone)) {
      if (p.facet == start) beam.cross_section_mm = p.polygon_mm;
    }
    for (double shrink : {1.0, 0.4}) {
      Beam shrunk = beam;
      const Eigen::Vector2d c = centroid(beam.cross_section_mm);
      for (auto& v : shrunk.cross_section_mm.vertices) v = c + shrink * (v - c);
      const BeamSplit split = split_beam_inside(stone.faces, shrunk, start);
      const double beam_area = area(shrunk.cross_section_mm);
      // All of it inside: the whole area goes to back-facet pieces (and slivers).
      EXPECT_NEAR(total_piece_area(split) + split.sliver_area_mm2, beam_area, 1e-12 * beam_area);
      EXPECT_LE(split.missed_area_mm2, 1e-12 * beam_area);
      if (shrink == 1.0) {
        // Closed form: the facet's area times |n . d|.
        EXPECT_NEAR(beam_area,
                    stone.geometry.facet_area_mm2[start] * -start_facet.normal_in_stone.dot(d),
                    1e-12 * beam_area);
      }
      for (const auto& piece : split.pieces) {
        EXPECT_GT(stone.facets[piece.facet].normal_in_stone.dot(d), 0.0);
        for (double path : piece.path_mm) EXPECT_GE(path, -1e-12);
      }
      check_hit_points(stone, shrunk, split, true, 1e-10);
      check_side_labels(stone, shrunk, split, 1e-12);
      // Samples fill the cross-section's bounding box; a slanted sliver of a facet covers
      // only part of it, so ask for a tenth of the samples to be decided by a ray.
      EXPECT_GT(check_by_rays(stone, shrunk, split, true, 3000, rng), 300);
    }
  }
}

TEST(BeamSplitInput, RejectsMalformedBeams) {
  const TestStone cube_stone = prepare(cube(1.0));
  const Eigen::Vector3d d(0, 0, -1);
  const Beam good = framed_beam(d, {1, 0, 0}, {0, 0, 5}, rectangle(-1, 1, -1, 1));
  SplitOptions options;
  options.source = "scene.json: beam 2";
  const auto expect_rejected = [&](const Beam& beam, const std::string& place) {
    try {
      split_beam_from_outside(cube_stone.faces, beam, options);
      ADD_FAILURE() << "accepted a beam with a bad " << place;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("scene.json: beam 2: " + place), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos);
    }
  };
  Beam b = good;
  b.direction_in_stone = 2 * d;
  expect_rejected(b, "direction");
  b = good;
  b.direction_in_stone = Eigen::Vector3d(NAN, 0, 1);
  expect_rejected(b, "direction");
  b = good;
  b.w_in_stone = -b.w_in_stone;  // left-handed frame
  expect_rejected(b, "cross-section frame");
  b = good;
  std::reverse(b.cross_section_mm.vertices.begin(), b.cross_section_mm.vertices.end());
  expect_rejected(b, "cross-section");  // clockwise
  b = good;
  b.cross_section_mm.vertices.resize(2);
  b.cross_section_mm.side_labels.resize(2);
  expect_rejected(b, "cross-section");
  b = good;
  b.cross_section_mm.side_labels.pop_back();
  expect_rejected(b, "cross-section");
  b = good;
  b.cross_section_mm.vertices[1].x() = INFINITY;
  expect_rejected(b, "cross-section");
  b = good;
  b.origin_in_stone.y() = NAN;
  expect_rejected(b, "origin");

  // Inside beams: the start facet must exist and face against the beam.
  EXPECT_THROW(split_beam_inside(cube_stone.faces, good, 17, options), InputError);
  EXPECT_THROW(split_beam_inside(cube_stone.faces, good, 5, options), InputError);  // -z: n.d = 1
  EXPECT_NO_THROW(split_beam_inside(cube_stone.faces, good, 4, options));
  EXPECT_NO_THROW(split_beam_inside(cube_stone.faces, good, -1, options));

  // Geometry of another stone.
  EXPECT_THROW(make_stone_faces(octahedron(1.0), cube_stone.geometry), std::invalid_argument);
}

TEST(BeamSplitInside, CubeChordLengthsClosedForm) {
  // A beam entering the cube's top face along -z leaves through the bottom: every vertex's
  // path is the cube's height 2, measured from the start facet +z.
  const TestStone cube_stone = prepare(cube(1.0));
  const Beam beam = framed_beam({0, 0, -1}, {1, 0, 0}, {0, 0, 1}, rectangle(-1, 1, -1, 1));
  const BeamSplit split = split_beam_inside(cube_stone.faces, beam, 4);
  ASSERT_EQ(split.pieces.size(), 1u);
  EXPECT_EQ(split.pieces[0].facet, 5);
  for (double path : split.pieces[0].path_mm) EXPECT_DOUBLE_EQ(path, 2.0);
  EXPECT_DOUBLE_EQ(split.pieces[0].area_mm2, 4.0);
  EXPECT_EQ(split.missed_area_mm2, 0.0);
  // Without a start facet the path is measured from the cross-section plane z = 1, too.
  const BeamSplit from_plane = split_beam_inside(cube_stone.faces, beam, -1);
  for (double path : from_plane.pieces[0].path_mm) EXPECT_DOUBLE_EQ(path, 2.0);
}

}  // namespace
}  // namespace facetlab::forward
