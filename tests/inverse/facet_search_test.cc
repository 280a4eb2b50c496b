#include "inverse/facet_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

PredictedBeam beam_on(std::vector<int> path) {
  PredictedBeam beam;
  beam.path = std::move(path);
  return beam;
}

// Facet f with `predicted` beams (path {f}), `matched` of them matched.
void add_facet(int facet, int predicted, int matched, std::vector<PredictedBeam>* beams,
               std::vector<MatchedTrace>* matches) {
  for (int k = 0; k < predicted; ++k) {
    beams->push_back(beam_on({facet}));
    if (k < matched) matches->push_back({0, beams->back(), static_cast<int>(matches->size())});
  }
}

// The shares of predicted beams matched: 0.40 for four facets (the median), 0.10 for a
// locked one (below half the median, 0.20), exactly 0.20 for one on the boundary (not
// locked); a facet with 2 matched of 10 predicted is unseen (fewer than four matched),
// one with 5 of 10 is neither (too few predicted beams for its share to count, and four or
// more matched), one with 2 of 40 both unseen and locked. Searched in the order of their
// shares, the smallest first.
TEST(FacetSearch, SearchesUnseenFacetsAndThoseLockedOntoWrongTraces) {
  std::vector<PredictedBeam> beams;
  std::vector<MatchedTrace> matches;
  for (int f = 0; f < 4; ++f) add_facet(f, 40, 16, &beams, &matches);
  add_facet(4, 40, 4, &beams, &matches);  // locked: 0.10
  add_facet(5, 40, 8, &beams, &matches);  // 0.20: not below half the median
  add_facet(6, 10, 2, &beams, &matches);  // unseen: 2 matched, share 0.20
  add_facet(7, 10, 5, &beams, &matches);  // 5 matched: seen; 10 beams: no share
  add_facet(8, 0, 0, &beams, &matches);   // no beam at all: unseen, share 0
  add_facet(9, 40, 2, &beams, &matches);  // 2 matched: unseen, and locked at 0.05
  const std::vector<SearchedFacet> searched = facets_to_search(10, matches, {beams});
  ASSERT_EQ(searched.size(), 4u);
  EXPECT_EQ(searched[0].facet, 8);
  EXPECT_TRUE(searched[0].unseen);
  EXPECT_EQ(searched[1].facet, 9);
  EXPECT_TRUE(searched[1].unseen);
  EXPECT_EQ(searched[2].facet, 4);
  EXPECT_FALSE(searched[2].unseen);
  EXPECT_EQ(searched[3].facet, 6);
  EXPECT_TRUE(searched[3].unseen);
  // Found again, the locked facet must land a tenth of its 40 beams; an unseen one, locked
  // or not, the search's own minimum.
  EXPECT_EQ(searched[2].min_explained, 4);
  EXPECT_EQ(searched[0].min_explained, 0);
  EXPECT_EQ(searched[1].min_explained, 0);
  EXPECT_EQ(searched[3].min_explained, 0);
}

// A beam meeting a facet twice is one of its beams, not two: facet 0's 40 beams, each
// reflected twice off it, with 16 matched, share 0.40 as facet 1's (40 and 16 once).
TEST(FacetSearch, ABeamMeetingAFacetTwiceCountsOnce) {
  std::vector<PredictedBeam> beams;
  std::vector<MatchedTrace> matches;
  for (int k = 0; k < 40; ++k) {
    beams.push_back(beam_on({0, 2, 0}));
    if (k < 16) matches.push_back({0, beams.back(), k});
  }
  add_facet(1, 40, 16, &beams, &matches);
  add_facet(3, 40, 4, &beams, &matches);  // locked: 0.10 against a median of 0.40
  const std::vector<SearchedFacet> searched = facets_to_search(4, matches, {beams});
  ASSERT_EQ(searched.size(), 1u);
  EXPECT_EQ(searched[0].facet, 3);
}

// The count the report's matched_traces and the hold of unconfirmed normals read: 16
// traces on the path 0 2 0 (facet 0 twice), 16 through facet 1, 4 through facet 3, none
// through facet 4.
TEST(FacetSearch, TracesPerFacetCountEachTraceOncePerFacet) {
  std::vector<PredictedBeam> beams;
  std::vector<MatchedTrace> matches;
  for (int k = 0; k < 16; ++k) matches.push_back({0, beam_on({0, 2, 0}), k});
  add_facet(1, 40, 16, &beams, &matches);
  add_facet(3, 40, 4, &beams, &matches);
  EXPECT_EQ(traces_per_facet(matches, 5), (std::vector<int>{16, 16, 16, 4, 0}));
  EXPECT_TRUE(meets_any({0, 2, 0}, {2, 4}));
  EXPECT_FALSE(meets_any({0, 2, 0}, {1, 3, 4}));
  EXPECT_FALSE(meets_any({}, {0}));
}

// Detection 0 is held by a beam through searched facet 1, 1 by a beam avoiding both
// searched facets, 2 by one through searched facet 4; 3 by nothing: 0, 2 and 3 are free.
TEST(FacetSearch, DetectionsHeldByAnySearchedFacetAreFree) {
  PhotoObservation photo;
  photo.detected.resize(4);
  const std::vector<MatchedTrace> matches = {
      {0, beam_on({0, 1}), 0}, {0, beam_on({2}), 1}, {0, beam_on({3, 4}), 2}};
  const std::vector<std::vector<int>> free = free_detections_for({1, 4}, matches, {photo});
  ASSERT_EQ(free.size(), 1u);
  EXPECT_EQ(free[0], (std::vector<int>{0, 2, 3}));
}

int facet_named(const forward::Stone& stone, const std::string& name) {
  for (std::size_t f = 0; f < stone.facets.size(); ++f)
    if (stone.facets[f].name == name) return static_cast<int>(f);
  return -1;
}

bool meets(const PredictedBeam& beam, int facet) {
  return std::find(beam.path.begin(), beam.path.end(), facet) != beam.path.end();
}

// The stone's own parameters with one facet's normal turned by 0.6 deg (about an axis
// across it), as a fit left off by a wrong first match.
FitParameters with_facet_turned(const forward::Stone& stone, int facet) {
  FitParameters off = initial_parameters(stone, 1);
  const Eigen::Vector3d normal = stone.facets[static_cast<std::size_t>(facet)].normal_in_stone;
  const Eigen::Vector3d turned =
      Eigen::AngleAxisd(0.6 * kPi / 180.0, normal.unitOrthogonal()) * normal;
  off.normals_in_stone[static_cast<std::size_t>(facet)] = {turned.x(), turned.y(), turned.z()};
  return off;
}

// Crown facet 1 of a chaton 0.6 deg off: two of its beams whose true traces are detected
// land > 5 px from them, and two other of its beams land held_off_px from two detections.
// The normal at which the beams of the traces' own paths land on them (to the 0.01 deg
// fine grid) explains no more, and is taken when it is closer by more than closer_by_px2
// (0.81 px^2): from 0.75 px off (1.125 px^2 in sum), not from 0.4 px (0.32 px^2 in sum,
// less than the margin whatever the other normal reaches). One photo. With flux agreement
// (weight 1.3 per decade^2, a flux sigma of 0.35 decades) 0.4 px is enough when the held
// detections are 5 times brighter than the beams that hold them: 0.7 decades, 2 flux sigmas,
// count as 2 centroid sigmas (0.36 px^2 each at 0.3 px), and the two then sum to 1.04 px^2.
TEST(FacetSearch, TakesANormalWhoseBeamsLandOnAsManyDetectionsMuchCloser) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone truth = testing::chaton_8mm();
  const PredictionOptions prediction;
  const std::vector<PredictedBeam> true_beams =
      predict_traces(truth, rig.stone_pose, rig, prediction);
  const int facet = facet_named(truth, "crown_1");
  ASSERT_GE(facet, 0);
  const std::size_t f = static_cast<std::size_t>(facet);
  const FitParameters off = with_facet_turned(truth, facet);
  const Eigen::Vector3d true_normal = truth.facets[f].normal_in_stone;
  const std::vector<std::vector<PredictedBeam>> beams = {
      predict_traces(stone_from_parameters(truth, off), rig.stone_pose, rig, prediction)};
  std::vector<DetectedTrace> true_traces, held;
  for (const PredictedBeam& b : beams[0]) {
    if (!meets(b, facet)) continue;
    const auto same = std::find_if(
        true_beams.begin(), true_beams.end(),
        [&](const PredictedBeam& t) { return t.path == b.path && t.events == b.events; });
    // Detected at the flux predicted at the current normal, as the fit compares them.
    if (same != true_beams.end() && (same->pixel - b.pixel).norm() > 5.0 && true_traces.size() < 2)
      true_traces.push_back({same->pixel, 0.0, b.flux_w, false, {}});
    else if (held.size() < 2)
      held.push_back({b.pixel, 0.0, b.flux_w, false, {}});
  }
  ASSERT_EQ(true_traces.size(), 2u);
  ASSERT_EQ(held.size(), 2u);
  auto search = [&](double held_off_px, double held_flux_factor = 1.0, double flux_weight = 0.0) {
    PhotoObservation photo;
    photo.rig = rig;
    photo.detected = true_traces;
    for (DetectedTrace d : held) {
      d.pixel += Eigen::Vector2d(0.0, held_off_px);
      d.flux *= held_flux_factor;
      photo.detected.push_back(d);
    }
    FacetSearchOptions options;
    options.flux_weight = flux_weight;
    options.log10_flux_scales = {0.0};
    return search_facet_normal(truth, off, facet, {photo}, beams, {{0, 1, 2, 3}}, options);
  };
  const std::optional<FacetSearchResult> found = search(0.75);
  ASSERT_TRUE(found.has_value()) << truth.facets[f].name;
  EXPECT_EQ(found->explained, 2);
  EXPECT_EQ(found->explained_before, 2);
  EXPECT_NEAR(found->rms_before_px, 0.75, 0.01);
  // Closer by the margin: a sum of squares below 2 (0.75 px)^2 - 0.81 px^2.
  EXPECT_LT(found->rms_px, std::sqrt((2 * 0.75 * 0.75 - FacetSearchOptions{}.closer_by_px2) / 2));
  const Eigen::Vector3d n(found->normal_in_stone[0], found->normal_in_stone[1],
                          found->normal_in_stone[2]);
  EXPECT_LT(testing::angle_deg(n, true_normal), 0.015);  // the 0.01 deg grid, diagonally
  EXPECT_FALSE(search(0.4).has_value());
  const double flux_weight = 1.0 / std::pow(2.5 * 0.35, 2);
  EXPECT_FALSE(search(0.4, 1.0, flux_weight).has_value());  // fluxes agree: positions decide
  const std::optional<FacetSearchResult> by_flux = search(0.4, 5.0, flux_weight);
  ASSERT_TRUE(by_flux.has_value());
  const Eigen::Vector3d n_by_flux(by_flux->normal_in_stone[0], by_flux->normal_in_stone[1],
                                  by_flux->normal_in_stone[2]);
  EXPECT_LT(testing::angle_deg(n_by_flux, true_normal), 0.015);
  EXPECT_FALSE(search(0.4, 3.0, flux_weight).has_value());  // 0.48 decades: 0.65 px^2 in all
}

// The facet's beams of a stone predicted with `parameters`, each with its pixel and flux.
std::vector<PredictedBeam> beams_of(const forward::Stone& stone, const FitParameters& parameters,
                                    int facet, const rig::Rig& rig) {
  std::vector<PredictedBeam> of_facet;
  for (const PredictedBeam& b : predict_traces(stone_from_parameters(stone, parameters),
                                               rig.stone_pose, rig, PredictionOptions{}))
    if (meets(b, facet)) of_facet.push_back(b);
  return of_facet;
}

DetectedTrace detection_of(const PredictedBeam& beam, double flux_factor, bool saturated) {
  DetectedTrace d;
  d.pixel = beam.pixel;
  d.flux = flux_factor * beam.flux_w;
  d.saturated = saturated;
  return d;
}

// Crown facet 1 of a chaton 0.6 deg off its truth. The photo has its beams' true traces, and
// decoys: the traces its beams would make were it turned 0.6 deg from the truth in a
// direction across the error (0.85 deg from the current normal), one more
// of them than of the true ones. By position alone the decoys win. Their fluxes are a
// hundred times the beams' (2 decades: a flux cost of 2.6 at a 0.35 decade flux sigma,
// where 1 is never matched), so with flux agreement they explain nothing, and the search
// goes to the truth. A saturated decoy's flux is a lower bound: 100x brighter still
// disagrees, but 100x dimmer does not, and the decoys win again; as they do when the
// beams' own fluxes are uncertain by decades. The predicted fluxes are
// those at the current normal, as in the fit; the photo's flux scale is 0.
TEST(FacetSearch, FluxAgreementKeepsBeamsOffDetectionsOfAnotherFlux) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone truth = testing::chaton_8mm();
  const int facet = facet_named(truth, "crown_1");
  ASSERT_GE(facet, 0);
  const std::size_t f = static_cast<std::size_t>(facet);
  const Eigen::Vector3d true_normal = truth.facets[f].normal_in_stone;
  const FitParameters off = with_facet_turned(truth, facet);
  FitParameters decoy = initial_parameters(truth, 1);
  const Eigen::Vector3d decoy_normal =
      Eigen::AngleAxisd(-0.6 * kPi / 180.0, true_normal.cross(true_normal.unitOrthogonal())) *
      true_normal;
  decoy.normals_in_stone[f] = {decoy_normal.x(), decoy_normal.y(), decoy_normal.z()};
  const std::vector<std::vector<PredictedBeam>> beams = {
      predict_traces(stone_from_parameters(truth, off), rig.stone_pose, rig, PredictionOptions{})};
  const std::vector<PredictedBeam> current = beams_of(truth, off, facet, rig);
  const std::vector<PredictedBeam> true_beams =
      beams_of(truth, initial_parameters(truth, 1), facet, rig);
  const std::vector<PredictedBeam> decoy_beams = beams_of(truth, decoy, facet, rig);
  // The predicted flux of the current beam on the same path.
  auto current_flux = [&](const PredictedBeam& b) {
    const auto same = std::find_if(current.begin(), current.end(), [&](const PredictedBeam& c) {
      return c.path == b.path && c.events == b.events;
    });
    return same == current.end() ? 0.0 : same->flux_w;
  };
  auto search = [&](double decoy_flux_factor, bool saturated, double flux_weight,
                    double beam_flux_sigma = 0.0) {
    PhotoObservation photo;
    photo.rig = rig;
    std::size_t true_traces = 0;
    for (const PredictedBeam& b : true_beams) {
      if (current_flux(b) <= 0.0 || true_traces == 3) continue;
      photo.detected.push_back(detection_of(b, current_flux(b) / b.flux_w, false));
      ++true_traces;
    }
    for (const PredictedBeam& b : decoy_beams) {
      if (current_flux(b) <= 0.0 || photo.detected.size() == 2 * true_traces + 1) continue;
      photo.detected.push_back(
          detection_of(b, decoy_flux_factor * current_flux(b) / b.flux_w, saturated));
    }
    EXPECT_EQ(true_traces, 3u);
    EXPECT_EQ(photo.detected.size(), 7u);
    std::vector<int> all(photo.detected.size());
    for (std::size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
    FacetSearchOptions options;
    options.flux_weight = flux_weight;
    options.log10_flux_scales = {0.0};
    std::vector<std::vector<PredictedBeam>> judged = beams;
    for (PredictedBeam& b : judged[0]) b.log10_flux_sigma = beam_flux_sigma;
    const std::optional<FacetSearchResult> found =
        search_facet_normal(truth, off, facet, {photo}, judged, {all}, options);
    if (!found) return Eigen::Vector3d(0.0, 0.0, 0.0);
    return Eigen::Vector3d(found->normal_in_stone[0], found->normal_in_stone[1],
                           found->normal_in_stone[2]);
  };
  const double flux_weight = 1.0 / std::pow(2.5 * 0.35, 2);
  // Within the 0.01 deg grid, diagonally.
  EXPECT_LT(testing::angle_deg(search(100.0, false, flux_weight), true_normal), 0.015);
  EXPECT_LT(testing::angle_deg(search(100.0, false, 0.0), decoy_normal), 0.015);
  EXPECT_LT(testing::angle_deg(search(100.0, true, flux_weight), true_normal), 0.015);
  EXPECT_LT(testing::angle_deg(search(0.01, true, flux_weight), decoy_normal), 0.015);
  // Beams whose own fluxes are uncertain by 2 decades (pair_flux_cost): a decoy's flux
  // cost falls to 2^2 / (1 / weight + 6.25 x 2^2) + ln(1 + 6.25 weight 2^2) / 6.25 = 0.72,
  // they land, and, four against three, they win again.
  EXPECT_LT(testing::angle_deg(search(100.0, false, flux_weight, 2.0), decoy_normal), 0.015);
  EXPECT_LT(testing::angle_deg(search(100.0, false, flux_weight, 0.1), true_normal), 0.015);
}

// Two wrong facets of a brilliant holding each other's traces, as the fit left lower
// girdle facets 4 and 11 at 0.4 deg (docs/reconstruction.md): every detection of a
// lower_girdle_11 beam is matched to one lower_girdle_4 beam that avoids facet 11. Searched alone,
// facet 11 sees its own traces taken by a beam that avoids it and finds nothing; searched together
// with facet 4, they are free, and the search finds facet 11's true normal to its fine grid.
// Release only: under ASan it repeats what DetectionsHeldByAnySearchedFacetAreFree and
// distance_slopes_test.cc's FacetSearch tests sanitize.
TEST(FacetSearchReleaseOnly, TwoLockedFacetsAreSearchedAgainstEachOthersTraces) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone truth = testing::brilliant_8mm();
  const int lg4 = facet_named(truth, "lower_girdle_4"),
            lg11 = facet_named(truth, "lower_girdle_11");
  ASSERT_GE(lg4, 0);
  ASSERT_GE(lg11, 0);
  PredictionOptions prediction;
  const std::vector<PredictedBeam> true_beams =
      predict_traces(truth, rig.stone_pose, rig, prediction);
  PhotoObservation photo;
  photo.rig = rig;
  for (const PredictedBeam& b : true_beams) {
    DetectedTrace d;
    d.pixel = b.pixel;
    photo.detected.push_back(d);
  }

  const FitParameters off = with_facet_turned(truth, lg11);
  const Eigen::Vector3d true_normal = truth.facets[lg11].normal_in_stone;
  const std::vector<std::vector<PredictedBeam>> beams = {
      predict_traces(stone_from_parameters(truth, off), rig.stone_pose, rig, prediction)};
  const auto owner = std::find_if(beams[0].begin(), beams[0].end(), [&](const PredictedBeam& b) {
    return meets(b, lg4) && !meets(b, lg11);
  });
  ASSERT_NE(owner, beams[0].end());
  std::vector<MatchedTrace> matches;
  int held_by_lg4 = 0;
  for (std::size_t j = 0; j < true_beams.size(); ++j) {
    const bool of_lg11 = meets(true_beams[j], lg11);
    held_by_lg4 += of_lg11 ? 1 : 0;
    matches.push_back({0, of_lg11 ? *owner : true_beams[j], static_cast<int>(j)});
  }
  ASSERT_GE(held_by_lg4, 10);

  const std::optional<FacetSearchResult> alone =
      search_facet_normal(truth, off, lg11, {photo}, beams,
                          free_detections_for({lg11}, matches, {photo}), FacetSearchOptions{});
  EXPECT_FALSE(alone.has_value());
  const std::optional<FacetSearchResult> together =
      search_facet_normal(truth, off, lg11, {photo}, beams,
                          free_detections_for({lg4, lg11}, matches, {photo}), FacetSearchOptions{});
  ASSERT_TRUE(together.has_value());
  const Eigen::Vector3d n(together->normal_in_stone[0], together->normal_in_stone[1],
                          together->normal_in_stone[2]);
  EXPECT_LT(testing::angle_deg(n, true_normal), 0.015);  // the 0.01 deg grid, diagonally
  // 0.6 deg off, the facet's beams land pixels to tens of pixels from their traces; one lands
  // within 1 px of some detection by chance with p ~ 1 % (FacetSearchOptions).
  EXPECT_LE(together->explained_before, 1);
}

}  // namespace
}  // namespace facetlab::inverse
