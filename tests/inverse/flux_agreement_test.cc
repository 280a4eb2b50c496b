#include "inverse/flux_agreement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace facetlab::inverse {
namespace {

// Predicted beams on a 25 px grid (no two within 1 px of another's detection) and their
// detections: the same pixel plus `noise_px`, flux = predicted x 10^(scale + N(0, sigma)).
struct FluxScene {
  std::vector<std::vector<PredictedBeam>> beams{1};
  std::vector<PhotoObservation> photos{1};
};

FluxScene flux_scene(int side, double log10_scale, double sigma_decades, double noise_px,
                     unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  FluxScene scene;
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      PredictedBeam beam;
      beam.pixel = Eigen::Vector2d(100.0 + 25.0 * i, 100.0 + 25.0 * j);
      beam.flux_w = 1e-6 * std::pow(10.0, -3.0 * unit(rng));  // four decades, as on a stone
      DetectedTrace detected;
      detected.pixel = beam.pixel + noise_px * Eigen::Vector2d(normal(rng), normal(rng));
      detected.flux = beam.flux_w * std::pow(10.0, log10_scale + sigma_decades * normal(rng));
      scene.beams[0].push_back(beam);
      scene.photos[0].detected.push_back(detected);
    }
  }
  return scene;
}

TEST(FluxAgreement, WeightIsOneOverTwoAndAHalfSigmaSquared) {
  // The definition in flux_agreement.h: 1 / (2.5 sigma)^2 from the spread of the log
  // ratios. 1600 pairs: the MAD estimate of sigma is within ~4 % (1 sigma), the weight
  // within ~8 %; the bound is 3 of those.
  for (double sigma : {0.05, 0.2, 0.4}) {
    const FluxScene scene = flux_scene(40, 7.5, sigma, 0.1, 3);
    const double weight = supported_flux_weight(scene.beams, scene.photos, {7.5}, 1e6, -1.0);
    const double expected = 1.0 / std::pow(2.5 * sigma, 2);
    EXPECT_NEAR(weight / expected, 1.0, 0.25) << "sigma " << sigma;
  }
}

TEST(FluxAgreement, CappedAtTheMaximumWeight) {
  const FluxScene scene = flux_scene(20, 7.5, 0.01, 0.1, 4);  // would support 1600
  EXPECT_EQ(supported_flux_weight(scene.beams, scene.photos, {7.5}, 16.0, -1.0), 16.0);
}

TEST(FluxAgreement, KeepsTheCurrentWeightWhenPositionsDoNotAgreeYet) {
  // Every detection 3 px from its beam: no pair within 1 px, nothing to judge fluxes by.
  FluxScene scene = flux_scene(20, 7.5, 0.2, 0.0, 5);
  for (DetectedTrace& d : scene.photos[0].detected) d.pixel += Eigen::Vector2d(3.0, 0.0);
  EXPECT_EQ(supported_flux_weight(scene.beams, scene.photos, {7.5}, 16.0, 9.0), 9.0);
}

TEST(FluxAgreement, SaturatedDetectionsDoNotCount) {
  // Saturated detections report a flux far too low (a lower bound): were they counted,
  // half the pairs would be 1 decade off and the weight would collapse.
  FluxScene scene = flux_scene(30, 7.5, 0.1, 0.1, 6);
  for (std::size_t i = 0; i < scene.photos[0].detected.size(); i += 2) {
    scene.photos[0].detected[i].flux *= 0.1;
    scene.photos[0].detected[i].saturated = true;
  }
  const double weight = supported_flux_weight(scene.beams, scene.photos, {7.5}, 1e6, -1.0);
  EXPECT_NEAR(weight / (1.0 / std::pow(2.5 * 0.1, 2)), 1.0, 0.3);
}

TEST(FluxAgreement, RankScaleOfExactlyScaledFluxesIsTheScale) {
  // Detections exactly 3.7e7 x the predicted fluxes, in a shuffled order: rank by rank the
  // ratios are all the scale.
  FluxScene scene = flux_scene(10, std::log10(3.7e7), 0.0, 0.0, 7);
  std::shuffle(scene.photos[0].detected.begin(), scene.photos[0].detected.end(), std::mt19937(8));
  const std::vector<double> scales = rank_flux_scales(scene.beams, scene.photos);
  ASSERT_EQ(scales.size(), 1u);
  EXPECT_NEAR(scales[0], std::log10(3.7e7), 1e-12);
}

// Three facets' distances each known to 10 um, moving a beam's flux by 30, -40 and 0
// decades per mm: 0.3 and 0.4 decades in quadrature, 0.5.
TEST(DistanceFluxSigma, AddsEachFacetsShareInQuadrature) {
  PredictedBeam beam;
  EXPECT_EQ(distance_flux_sigma(beam, 0.01), 0.0);
  beam.distance_slopes = {{3, 1.2, Eigen::Vector2d::Zero(), 30.0},
                          {5, 0.9, Eigen::Vector2d::Zero(), -40.0},
                          {8, 2.1, Eigen::Vector2d(1.0, 0.0), 0.0}};
  EXPECT_NEAR(distance_flux_sigma(beam, 0.01), 0.5, 1e-12);
}

// A re-simulated beam takes the sigma of its own path (facets and events) in its own photo,
// and keeps its own where its path has none.
TEST(FluxSigmasByPath, CarryOverToTheSamePathInTheSamePhoto) {
  auto beam = [](std::vector<int> path, std::string events, double sigma) {
    PredictedBeam b;
    b.path = std::move(path);
    b.events = std::move(events);
    b.log10_flux_sigma = sigma;
    return b;
  };
  const FluxSigmasByPath sigmas = flux_sigmas_by_path(
      {{beam({0, 3}, "TT", 0.2), beam({0, 3, 1}, "TRT", 0.0)}, {beam({0, 4}, "TT", 0.7)}});
  std::vector<std::vector<PredictedBeam>> again = {
      {beam({0, 4}, "TT", 0.0), beam({0, 3}, "TT", 0.0), beam({0, 3}, "TRT", 0.05)},
      {beam({0, 4}, "TT", 0.0)}};
  carry_flux_sigmas(sigmas, &again);
  EXPECT_EQ(again[0][0].log10_flux_sigma, 0.0);   // that path has a sigma in photo 2 only
  EXPECT_EQ(again[0][1].log10_flux_sigma, 0.2);   // same path, same photo
  EXPECT_EQ(again[0][2].log10_flux_sigma, 0.05);  // other events: keeps its own
  EXPECT_EQ(again[1][0].log10_flux_sigma, 0.7);
}

}  // namespace
}  // namespace facetlab::inverse
