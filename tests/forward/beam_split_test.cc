// Beam splits with closed-form answers (a cube, an octahedron, grazing facets), inside
// beams and malformed input.

#include "forward/beam_split.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "tests/forward/beam_split_checks.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using test::check_by_rays;
using test::check_hit_points;
using test::check_side_labels;
using test::cube;
using test::exact_intersection_area;
using test::facet;
using test::framed_beam;
using test::octahedron;
using test::prepare;
using test::random_stone;
using test::random_unit;
using test::rectangle;
using test::silhouette;
using test::TestStone;
using test::total_piece_area;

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
  const Eigen::Rotation2Dd turn(kPi / 6);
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
