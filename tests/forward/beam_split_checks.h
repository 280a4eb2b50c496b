#pragma once

// Shared by the beam-split tests (beam_split_test.cc, beam_split_random_test.cc): test stones,
// beams, and the checks of a split against independent references (rays traced by brute
// force, exact areas from tests/forward/exact_polygons.h).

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

#include "tests/forward/exact_polygons.h"
#include "tests/forward/test_stones.h"
#include "util/error.h"

#include "forward/stone_geometry.h"
#include "util/math.h"

namespace facetlab::forward::test {

// Worst errors go into the test XML (--gtest_output=xml) in full precision.
inline std::string scientific(double value) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << value;
  return out.str();
}

// The silhouette computed independently of the split: the exact convex hull of all stone
// vertices projected along d (projection written out here, not the library's).
inline std::vector<Eigen::Vector2d> silhouette(const StoneGeometry& geometry, const Beam& beam) {
  std::vector<Eigen::Vector2d> points;
  for (const auto& v : geometry.vertices_in_stone) {
    const Eigen::Vector3d r = v - beam.origin_in_stone;
    points.emplace_back(r.dot(beam.u_in_stone), r.dot(beam.w_in_stone));
  }
  return exact_convex_hull(points);
}

inline Facet facet(const std::string& name, const Eigen::Vector3d& normal, double distance_mm) {
  return {name, "side", normal.normalized(), distance_mm};
}

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> gauss;
  for (;;) {
    const Eigen::Vector3d v(gauss(rng), gauss(rng), gauss(rng));
    if (v.norm() > 1e-3) return v.normalized();
  }
}

inline double stone_scale(const StoneGeometry& geometry) {
  double r = 0.0;
  for (const auto& v : geometry.vertices_in_stone) r = std::max(r, v.norm());
  return r;
}

// Random convex stone: random unit normals, distances in [0.8, 1.2] mm; redrawn until the
// planes bound a solid.
inline std::vector<Facet> random_stone(std::mt19937_64& rng, int count) {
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

inline TestStone prepare(std::vector<Facet> facets) {
  TestStone s;
  s.geometry = compute_geometry(facets, "test");
  s.faces = make_stone_faces(facets, s.geometry);
  s.facets = std::move(facets);
  return s;
}

// A beam with an explicit (u, w) frame, w = d x u.
inline Beam framed_beam(const Eigen::Vector3d& d, const Eigen::Vector3d& u,
                        const Eigen::Vector3d& origin, std::vector<Eigen::Vector2d> section) {
  Beam beam;
  beam.direction_in_stone = d;
  beam.u_in_stone = u;
  beam.w_in_stone = d.cross(u);
  beam.origin_in_stone = origin;
  beam.cross_section_mm = labelled_polygon(std::move(section));
  return beam;
}

inline std::vector<Eigen::Vector2d> rectangle(double x0, double x1, double y0, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Random convex polygon: points at >= 0.1 rad spaced sorted angles on a rotated ellipse.
inline std::vector<Eigen::Vector2d> random_convex(std::mt19937_64& rng,
                                                  const Eigen::Vector2d& center, double size) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = 3 + static_cast<int>(unit(rng) * 8);
  std::vector<double> angle;
  while (static_cast<int>(angle.size()) < n) {
    const double t = 2 * kPi * unit(rng);
    if (std::all_of(angle.begin(), angle.end(),
                    [&](double a) { return std::abs(std::remainder(a - t, 2 * kPi)) > 0.1; })) {
      angle.push_back(t);
    }
  }
  std::sort(angle.begin(), angle.end());
  const double a = size * (0.3 + unit(rng)), b = size * (0.3 + unit(rng)),
               rot = 2 * kPi * unit(rng);
  std::vector<Eigen::Vector2d> v;
  for (double t : angle) {
    const Eigen::Vector2d e(a * std::cos(t), b * std::sin(t));
    v.push_back(center + Eigen::Rotation2Dd(rot) * e);
  }
  return v;
}

inline double min_side_distance(const ConvexPolygon2& p, const Eigen::Vector2d& point) {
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

inline RayAnswer trace_ray(const std::vector<Facet>& facets, const Eigen::Vector3d& p,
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
inline int check_by_rays(const TestStone& stone, const Beam& beam, const BeamSplit& split,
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

inline double total_piece_area(const BeamSplit& split) {
  double sum = 0.0;
  for (const auto& piece : split.pieces) sum += piece.area_mm2;
  return sum;
}

// Hit points lie on their facet's plane and on the solid; they project back onto their
// cross-section vertex; path lengths are the chord (inside) or the distance from the
// cross-section plane (outside) found by brute force.
inline void check_hit_points(const TestStone& stone, const Beam& beam, const BeamSplit& split,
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
inline void check_side_labels(const TestStone& stone, const Beam& beam, const BeamSplit& split,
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

}  // namespace facetlab::forward::test
