#include "inverse/match_costs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "inverse/correspondence.h"
#include "tests/inverse/match_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::detected_at;
using testing::predicted_at;

// A detection twice as bright as its beam predicts, at the photo's scale of 3.7e7 units
// per watt, disagrees by log10(2) decades; half as bright, by -log10(2), except when
// saturated: its flux is then a lower bound and agrees. Unknown fluxes (<= 0) never
// disagree.
TEST(FluxDisagreement, IsTheLogRatioLessTheScaleOneSidedWhenSaturated) {
  const double scale = std::log10(3.7e7);
  DetectedTrace d;
  d.flux = 2.0 * 3.7e7 * 1e-6;
  EXPECT_NEAR(flux_disagreement_decades(1e-6, d, scale), std::log10(2.0), 1e-12);
  d.flux = 0.5 * 3.7e7 * 1e-6;
  EXPECT_NEAR(flux_disagreement_decades(1e-6, d, scale), -std::log10(2.0), 1e-12);
  d.saturated = true;
  EXPECT_EQ(flux_disagreement_decades(1e-6, d, scale), 0.0);
  d.flux = 2.0 * 3.7e7 * 1e-6;
  EXPECT_NEAR(flux_disagreement_decades(1e-6, d, scale), std::log10(2.0), 1e-12);
  EXPECT_EQ(flux_disagreement_decades(0.0, d, scale), 0.0);
  d.flux = 0.0;
  EXPECT_EQ(flux_disagreement_decades(1e-6, d, scale), 0.0);
}

// Weight 16 is a spread of sigma = 1 / (2.5 x 4) = 0.1 decade. A prediction uncertain by
// 0.3 decade more widens it to s^2 = 0.1^2 + 0.3^2 = 0.1: the negative log-likelihood of
// N(0, s^2), dlog^2 / (2 s^2) + ln s, less ln sigma, times 2 / 2.5^2 (which makes an exact
// prediction cost 16 dlog^2), is written out here; with ln(s^2 / sigma^2) = ln 10.
TEST(PairFluxCost, IsTheLikelihoodOfTheWidenedSpread) {
  DetectedTrace d;
  d.flux = 2.0 * 1e-6;  // scale 0: 2x the prediction's 1e-6 W
  const double dlog = std::log10(2.0);
  EXPECT_NEAR(pair_flux_cost(16.0, 1e-6, 0.0, d, 0.0), 16.0 * dlog * dlog, 1e-12);
  const double sigma = 0.1, s2 = 0.1;
  const double nll = dlog * dlog / (2 * s2) + 0.5 * std::log(s2) - std::log(sigma);
  EXPECT_NEAR(pair_flux_cost(16.0, 1e-6, 0.3, d, 0.0), 2.0 / 6.25 * nll, 1e-12);
  EXPECT_NEAR(pair_flux_cost(16.0, 1e-6, 0.3, d, 0.0), 1.6 * dlog * dlog + std::log(10.0) / 6.25,
              1e-12);
  // No flux term: without a weight, or with either flux unknown.
  EXPECT_EQ(pair_flux_cost(0.0, 1e-6, 0.3, d, 0.0), 0.0);
  EXPECT_EQ(pair_flux_cost(16.0, 0.0, 0.3, d, 0.0), 0.0);
  d.flux = 0.0;
  EXPECT_EQ(pair_flux_cost(16.0, 1e-6, 0.3, d, 0.0), 0.0);
}

// The implementation's pair cost is the documented formula, term by term, on random pairs
// with every term present (and the saturated one-sidedness and angle wrapping exercised).
TEST(PairCost, IsTheDocumentedFormula) {
  std::mt19937 rng(20261221);
  std::uniform_real_distribution<double> unit(0, 1), angle(-3 * kPi, 3 * kPi);
  MatchOptions o;
  CostModel model;
  model.gate_px = 7;
  model.log10_flux_scale = 0.3;
  model.flux_weight = o.flux_weight;
  model.protrusion_weight = o.protrusion_weight;
  for (int trial = 0; trial < 200; ++trial) {
    PredictedTrace p;
    p.flux_w = std::pow(10.0, -3 - 2 * unit(rng));
    DetectedTrace d;
    d.flux = std::pow(10.0, -2.7 - 2 * unit(rng));
    d.saturated = unit(rng) < 0.3;
    for (int k = 0; k < 1 + trial % 3; ++k) p.protrusion_angles_rad.push_back(angle(rng));
    for (int k = 0; k < 1 + trial % 2; ++k) d.protrusion_angles_rad.push_back(angle(rng));
    const double residual_px = 7 * unit(rng);
    EXPECT_NEAR(pair_cost(p, d, residual_px, model),
                testing::documented_cost(p, d, residual_px, 7, 0.3, o), 1e-12)
        << "trial " << trial;
  }
}

// Protrusion angles are directions: they are compared modulo 2 pi, each to the nearest on
// the other side.
TEST(ProtrusionDisagreement, IsTheMeanNearestAngleModuloTwoPi) {
  EXPECT_EQ(protrusion_disagreement_rad({}, {0.3}), 0.0);
  EXPECT_NEAR(protrusion_disagreement_rad({0.1}, {0.1 + 2 * kPi}), 0.0, 1e-12);
  // 0 -> 0.2 (the nearer of 0.2 and 3), then 0.2 -> 0 and 3 -> 0: (0.2 + 0.2 + 3) / 3.
  EXPECT_NEAR(protrusion_disagreement_rad({0.0}, {0.2, 3.0}), 3.4 / 3, 1e-12);
}

// ---- The flux and protrusion terms decide what distance cannot ----

TEST(MatchTraces, FluxOverridesTheNearerAssignment) {
  // Two predictions and two detections on the corners of a 5 x 10 px rectangle. The
  // nearer assignment (5 px each) pairs fluxes 2 decades apart: cost 25/1600 + 0.25 * 2^2
  // >= 1, never taken; the crossed one (sqrt(125) px, equal fluxes) costs 125/1600 each.
  MatchOptions o;
  o.use_displacement_model = false;
  o.log10_flux_scale = 0;
  const std::vector<PredictedTrace> predicted = {predicted_at(0, 0, 1), predicted_at(0, 10, 100)};
  const std::vector<DetectedTrace> detected = {detected_at(5, 10, 1), detected_at(5, 0, 100)};
  const MatchResult r = match_traces(predicted, detected, o);
  ASSERT_EQ(r.matches.size(), 2u);
  EXPECT_EQ(r.matches[0].detected, 0);
  EXPECT_EQ(r.matches[1].detected, 1);
  EXPECT_NEAR(r.matches[0].cost, 125.0 / 1600, 1e-12);
}

TEST(MatchTraces, SaturatedFluxIsALowerBound) {
  // One prediction (flux 100) and two candidates: A at 5 px reading `a_flux`, B at 8 px
  // reading 100 * 10^0.5 (cost 64/1600 + 0.25 * 0.5^2 = 0.1025, unsaturated).
  //   A saturated, reads 10 (fainter: a lower bound, no disagreement): 25/1600 -> A.
  //   A unsaturated, reads 10: 25/1600 + 0.25 = 0.27 -> B.
  //   A saturated, reads 1000 (brighter than predicted: disagrees): 0.27 -> B.
  MatchOptions o;
  o.use_displacement_model = false;
  o.log10_flux_scale = 0;
  const std::vector<PredictedTrace> predicted = {predicted_at(0, 0, 100)};
  auto choice = [&](double a_flux, bool a_saturated) {
    std::vector<DetectedTrace> detected = {detected_at(5, 0, a_flux),
                                           detected_at(0, 8, 100 * std::sqrt(10.0))};
    detected[0].saturated = a_saturated;
    const MatchResult r = match_traces(predicted, detected, o);
    return r.matches.size() == 1 ? r.matches[0].detected : -1;
  };
  EXPECT_EQ(choice(10, true), 0);
  EXPECT_EQ(choice(10, false), 1);
  EXPECT_EQ(choice(1000, true), 1);
}

// Plain gated assignment (no displacement model) at a flux scale of 0.
MatchOptions plain_gate(double gate_px, double flux_weight) {
  MatchOptions o;
  o.use_displacement_model = false;
  o.gate_px = gate_px;
  o.log10_flux_scale = 0;
  o.flux_weight = flux_weight;
  return o;
}

TEST(MatchTraces, APredictionsOwnFluxSigmaWidensItsFluxGate) {
  // A beam predicted 2.3x brighter than its detection, 0.5 px off: at weight 16 its flux
  // costs 16 x log10(2.3)^2 = 2.1 and it stays unmatched; with a flux sigma of 0.3 decade
  // it costs 1.6 x log10(2.3)^2 + ln(10) / 6.25 (PairFluxCost) and, with (0.5 / 3)^2 for
  // the distance, 0.61: the pair is taken.
  const MatchOptions o = plain_gate(3, 16);
  PredictedTrace sliver = predicted_at(0, 0, 2.3);
  const std::vector<DetectedTrace> detected = {detected_at(0.5, 0, 1.0)};
  EXPECT_TRUE(match_traces({sliver}, detected, o).matches.empty());
  sliver.log10_flux_sigma = 0.3;
  const MatchResult r = match_traces({sliver}, detected, o);
  ASSERT_EQ(r.matches.size(), 1u);
  const double dlog = std::log10(2.3);
  EXPECT_NEAR(r.matches[0].cost, 1.6 * dlog * dlog + std::log(10.0) / 6.25 + 0.25 / 9, 1e-9);
}

TEST(MatchTraces, ABeamWhoseFluxAgreesBeatsASliverWhoseFluxCannotDisagree) {
  // Two beams of the same facet near one detection (a brilliant's upper girdle facet 0.4
  // deg off, docs/reconstruction.md): a sliver 0.6 px away predicted 5x too dim whose flux
  // the distances move by 2.3 decades, and the beam of the true path 2.5 px away whose
  // flux agrees to 10 %. At weight 6.9 the sliver's flux costs
  // 6.9 / 229 x 0.7^2 + ln(229) / 6.25 = 0.88, with its distance 0.92; the true beam's
  // 6.9 x 0.04^2 + (2.5 / 3)^2 = 0.70. Without the likelihood's ln term the sliver would
  // cost 0.055 and win.
  const MatchOptions o = plain_gate(3, 6.9);
  PredictedTrace sliver = predicted_at(0.6, 0, std::pow(10.0, -0.7));
  sliver.log10_flux_sigma = 2.3;
  const PredictedTrace true_path = predicted_at(0, 2.5, std::pow(10.0, -0.04));
  const MatchResult r = match_traces({sliver, true_path}, {detected_at(0, 0, 1.0)}, o);
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_EQ(r.matches[0].predicted, 1);
}

TEST(MatchTraces, ProtrusionDirectionsOverrideTheNearerAssignment) {
  // The rectangle again with equal fluxes: the nearer pairs have protrusions 90 deg apart
  // (cost 25/1600 + 0.4 (pi/2)^2 > 1, never taken), the crossed ones agree (one angle
  // given as pi/2 + 2 pi: the same direction).
  MatchOptions o;
  o.use_displacement_model = false;
  o.flux_weight = 0;
  std::vector<PredictedTrace> predicted = {predicted_at(0, 0), predicted_at(0, 10)};
  predicted[0].protrusion_angles_rad = {0};
  predicted[1].protrusion_angles_rad = {kPi / 2};
  std::vector<DetectedTrace> detected = {detected_at(5, 10), detected_at(5, 0)};
  detected[0].protrusion_angles_rad = {0.05};
  detected[1].protrusion_angles_rad = {kPi / 2 + 2 * kPi};
  const MatchResult r = match_traces(predicted, detected, o);
  ASSERT_EQ(r.matches.size(), 2u);
  EXPECT_EQ(r.matches[0].detected, 0);
  EXPECT_EQ(r.matches[1].detected, 1);
  EXPECT_NEAR(r.matches[0].cost, 125.0 / 1600 + 0.4 * 0.05 * 0.05, 1e-12);
  EXPECT_NEAR(r.matches[1].cost, 125.0 / 1600, 1e-12);
}

}  // namespace
}  // namespace facetlab::inverse
