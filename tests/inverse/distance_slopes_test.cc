#include "inverse/distance_slopes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "inverse/facet_search.h"
#include "inverse/fit_problem.h"
#include "inverse/flux_agreement.h"
#include "inverse/trace_cost.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using PathKey = std::pair<std::vector<int>, std::string>;

PhotoObservation photo_on(const rig::Rig& rig) {
  PhotoObservation photo;
  photo.rig = rig;
  return photo;
}

PredictionOptions prediction_options() {
  PredictionOptions options;
  options.limits = {8, 1e-5, 0.0, 200'000};
  return options;
}

// The slopes against an independent computation: the whole prediction redone with every
// facet distance moved by up to 3 um at once (more than the slopes' own step, many facets
// together, so linearity and additivity are both tested). The fit's model of a
// beam's pixel (its central ray followed along its path, plus the frozen correction, plus
// the slopes) must follow the redone prediction's energy centroids much better than the
// model without slopes does.
TEST(DistanceSlopes, PredictHowTheCentroidsMoveWithTheDistances) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone cad = testing::chaton_8mm();
  const PhotoObservation photo = photo_on(rig);
  const FitParameters at = initial_parameters(cad, 1);
  std::vector<PredictedBeam> beams = predict_traces(cad, rig.stone_pose, rig, prediction_options());
  add_distance_slopes(cad, at, photo, 0, prediction_options(), 2e-3, &beams);

  FitParameters moved = at;
  for (std::size_t f = 0; f < moved.distances_mm.size(); ++f)
    moved.distances_mm[f] += 3e-3 * std::sin(1.7 * static_cast<double>(f) + 0.3);
  std::map<PathKey, Eigen::Vector2d> redone;
  for (const PredictedBeam& b :
       predict_traces(stone_from_parameters(cad, moved), rig.stone_pose, rig, prediction_options()))
    redone[{b.path, b.events}] = b.pixel;

  const double n = cad.material.refractive_index.at(rig.laser.wavelength_nm);
  double with_sum = 0.0, without_sum = 0.0;
  int compared = 0, sloped = 0;
  FitParameters copy = moved;
  for (const PredictedBeam& beam : beams) {
    const auto truth = redone.find({beam.path, beam.events});
    if (truth == redone.end()) continue;
    PredictedBeam bare = beam;
    bare.distance_slopes.clear();
    auto model_px = [&](const PredictedBeam& b) {
      const TracePositionCost cost(&rig, seat_base_rotation(rig, 0.0), b, Eigen::Vector2d::Zero(),
                                   1.0, n);
      const std::vector<double*> blocks = position_blocks(cost, blocks_of(&copy), 0);
      double pixel[2] = {0.0, 0.0};
      EXPECT_TRUE(cost(blocks.data(), pixel));
      return Eigen::Vector2d(pixel[0], pixel[1]);
    };
    const double without = (model_px(bare) - truth->second).norm();
    if (without < 0.02) continue;  // a beam the distances barely move: nothing to learn
    with_sum += (model_px(beam) - truth->second).squaredNorm();
    without_sum += without * without;
    ++compared;
    sloped += beam.distance_slopes.empty() ? 0 : 1;
  }
  ASSERT_GT(compared, 10);
  EXPECT_EQ(sloped, compared);
  // The slopes remove at least 95 % of the model's squared error. Not all of it: the deep
  // beams are slivers tens of um wide, whose centroids are not linear in the distances
  // over microns (measured: 99 % removed at 2 um, 95 % at 4 um, none at 6 um).
  EXPECT_LT(with_sum, 0.05 * without_sum) << compared << " beams";
}

// A beam's flux sigma against brute force: the chaton predicted again with every facet
// distance drawn from N(0, 1 um) about the CAD, 40 times; the spread of each beam's
// log10 flux over the draws is what distance_flux_sigma predicts from its slopes at 1 um.
// 40 draws estimate a standard deviation to ~11 %; beams whose flux the distances barely
// move (under 1e-4 decade) are left out, as are paths some draw does not produce.
TEST(DistanceFluxSigma, IsTheFluxSpreadOfRandomDistanceErrors) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone cad = testing::chaton_8mm();
  const FitParameters at = initial_parameters(cad, 1);
  std::vector<PredictedBeam> beams = predict_traces(cad, rig.stone_pose, rig, prediction_options());
  add_distance_slopes(cad, at, photo_on(rig), 0, prediction_options(), 2e-3, &beams);

  constexpr int kDraws = 40;
  constexpr double kSigmaMm = 1e-3;
  std::mt19937 rng(20261220);
  std::normal_distribution<double> normal(0.0, kSigmaMm);
  std::map<PathKey, std::vector<double>> log10_flux;  // per path, one value per draw
  for (int k = 0; k < kDraws; ++k) {
    FitParameters drawn = at;
    for (double& d : drawn.distances_mm) d += normal(rng);
    for (const PredictedBeam& b : predict_traces(stone_from_parameters(cad, drawn), rig.stone_pose,
                                                 rig, prediction_options()))
      log10_flux[{b.path, b.events}].push_back(std::log10(b.flux_w));
  }
  int compared = 0;
  for (const PredictedBeam& beam : beams) {
    const double predicted = distance_flux_sigma(beam, kSigmaMm);
    const auto draws = log10_flux.find({beam.path, beam.events});
    if (predicted < 1e-4 || draws == log10_flux.end() || draws->second.size() != kDraws) continue;
    double mean = 0.0, sum_squares = 0.0;
    for (double v : draws->second) mean += v / kDraws;
    for (double v : draws->second) sum_squares += (v - mean) * (v - mean);
    const double measured = std::sqrt(sum_squares / (kDraws - 1));
    EXPECT_NEAR(measured / predicted, 1.0, 0.35) << path_names(cad, beam.path);
    ++compared;
  }
  EXPECT_GT(compared, 10);
}

// The flux residual is the documented first-order model (inverse/trace_cost.h), written out.
TEST(TraceFluxCost, IsTheLogRatioMovedByTheDistanceSlopes) {
  PredictedBeam beam;
  beam.flux_w = 2.5e-6;
  beam.distance_slopes = {{3, 1.20, Eigen::Vector2d::Zero(), 40.0},
                          {7, 2.00, Eigen::Vector2d::Zero(), -15.0}};
  const double observed = std::log10(2.9e-6);
  const TraceFluxCost cost(beam, observed, 0.05);
  double d3 = 1.21, d7 = 1.997;
  const double* blocks[] = {&d3, &d7};
  double residual = 0.0;
  ASSERT_TRUE(cost(blocks, &residual));
  const double predicted = std::log10(2.5e-6) + 40.0 * (1.21 - 1.20) - 15.0 * (1.997 - 2.00);
  EXPECT_NEAR(residual, (observed - predicted) / 0.05, 1e-12);
}

// A brilliant's upper girdle facet, turned 0.6 deg off the truth while every other facet
// is right: the direct search finds it again from the detections alone (the truth's
// traces), to the fine grid's step, and says how many beams it explains.
TEST(FacetSearch, FindsAFacetThatNoTraceConstrains) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone truth = testing::brilliant_8mm();
  PhotoObservation photo = photo_on(rig);
  for (const PredictedBeam& b : predict_traces(truth, rig.stone_pose, rig, prediction_options())) {
    DetectedTrace d;
    d.pixel = b.pixel;
    photo.detected.push_back(d);
  }
  int facet = -1;
  for (std::size_t f = 0; f < truth.facets.size(); ++f)
    if (truth.facets[f].name == "upper_girdle_6") facet = static_cast<int>(f);
  ASSERT_GE(facet, 0);

  FitParameters off = initial_parameters(truth, 1);
  const Eigen::Vector3d true_normal = truth.facets[facet].normal_in_stone;
  const Eigen::Vector3d axis = true_normal.unitOrthogonal();
  const Eigen::Vector3d turned = Eigen::AngleAxisd(0.6 * kPi / 180.0, axis) * true_normal;
  off.normals_in_stone[facet] = {turned.x(), turned.y(), turned.z()};
  const std::vector<std::vector<PredictedBeam>> beams = {
      predict_traces(stone_from_parameters(truth, off), rig.stone_pose, rig, prediction_options())};
  std::vector<std::vector<int>> free(1);
  for (std::size_t j = 0; j < photo.detected.size(); ++j) free[0].push_back(static_cast<int>(j));

  const std::optional<FacetSearchResult> found =
      search_facet_normal(truth, off, facet, {photo}, beams, free, FacetSearchOptions{});
  ASSERT_TRUE(found.has_value());
  const Eigen::Vector3d n(found->normal_in_stone[0], found->normal_in_stone[1],
                          found->normal_in_stone[2]);
  EXPECT_LT(testing::angle_deg(n, true_normal), 0.015);  // the 0.01 deg grid, diagonally
  EXPECT_GE(found->explained, 3);
  // 0.6 deg off, the facet's beams land pixels to tens of pixels from their traces; one lands
  // within 1 px of some detection by chance with p ~ 1 % (FacetSearchOptions).
  EXPECT_LE(found->explained_before, 1);
}

// Without the facet's traces among the detections there is nothing to find: no normal
// gathers three beams within 1 px of the detections that remain.
TEST(FacetSearch, FindsNothingWhereNothingIsToBeFound) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone truth = testing::brilliant_8mm();
  int facet = -1;
  for (std::size_t f = 0; f < truth.facets.size(); ++f)
    if (truth.facets[f].name == "upper_girdle_6") facet = static_cast<int>(f);
  PhotoObservation photo = photo_on(rig);
  for (const PredictedBeam& b : predict_traces(truth, rig.stone_pose, rig, prediction_options())) {
    if (std::find(b.path.begin(), b.path.end(), facet) != b.path.end()) continue;
    DetectedTrace d;
    d.pixel = b.pixel;
    photo.detected.push_back(d);
  }
  const FitParameters at = initial_parameters(truth, 1);
  const std::vector<std::vector<PredictedBeam>> beams = {
      predict_traces(truth, rig.stone_pose, rig, prediction_options())};
  std::vector<std::vector<int>> free(1);
  for (std::size_t j = 0; j < photo.detected.size(); ++j) free[0].push_back(static_cast<int>(j));
  EXPECT_FALSE(search_facet_normal(truth, at, facet, {photo}, beams, free, FacetSearchOptions{})
                   .has_value());
}

}  // namespace
}  // namespace facetlab::inverse
