// Beam splits of random stones and beams against independent references: the exact
// silhouette, rays traced by brute force, and the beam clipped by every reaching facet.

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

namespace facetlab::forward {
namespace {

using test::check_by_rays;
using test::check_hit_points;
using test::check_side_labels;
using test::exact_area;
using test::exact_intersection_area;
using test::facet;
using test::prepare;
using test::random_convex;
using test::random_stone;
using test::random_unit;
using test::rectangle;
using test::scientific;
using test::silhouette;
using test::TestStone;
using test::total_piece_area;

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

}  // namespace
}  // namespace facetlab::forward
