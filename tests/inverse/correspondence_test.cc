#include "inverse/correspondence.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "tests/inverse/match_fixtures.h"
#include "util/error.h"

namespace facetlab::inverse {
namespace {

using testing::detected_at;
using testing::Layout;
using testing::make_layout;
using testing::predicted_at;

// ---- Degenerate inputs ----

TEST(MatchTraces, EmptySidesLeaveEverythingUnmatched) {
  const std::vector<PredictedTrace> predicted = {predicted_at(10, 10), predicted_at(50, 50)};
  const std::vector<DetectedTrace> detected = {detected_at(10, 10)};
  for (bool model : {true, false}) {
    MatchOptions o;
    o.use_displacement_model = model;
    MatchResult r = match_traces({}, detected, o);
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(r.unmatched_detected, std::vector<int>{0});
    r = match_traces(predicted, {}, o);
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(r.unmatched_predicted, (std::vector<int>{0, 1}));
    EXPECT_EQ(r.displacement_px.size(), 2u);
    r = match_traces({}, {}, o);
    EXPECT_TRUE(r.matches.empty() && r.unmatched_predicted.empty() && r.unmatched_detected.empty());
  }
}

TEST(MatchTraces, OneEachWithinReachIsMatched) {
  const std::vector<PredictedTrace> predicted = {predicted_at(100, 100)};
  const std::vector<DetectedTrace> detected = {detected_at(112, 91)};
  // Without the model: raw distance 15 px inside the 40 px gate.
  MatchOptions plain;
  plain.use_displacement_model = false;
  MatchResult r = match_traces(predicted, detected, plain);
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_NEAR(r.matches[0].distance_px, 15, 1e-12);
  // With it: the pair's own displacement is the shift, and the residual vanishes.
  r = match_traces(predicted, detected, {});
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_LT(r.matches[0].distance_px, 1e-9);
  EXPECT_LT((r.global_shift_px - Eigen::Vector2d(12, -9)).norm(), 1e-9);
}

TEST(MatchTraces, DetectionsFarOutsideTheGateStayUnmatched) {
  // Every detection is > max_displacement_px + gate_px (90 px) from every prediction.
  std::vector<PredictedTrace> predicted;
  std::vector<DetectedTrace> detected;
  for (int k = 0; k < 20; ++k) {
    predicted.push_back(predicted_at(100 + 40 * k, 100));
    detected.push_back(detected_at(100 + 40 * k, 400));
  }
  for (bool model : {true, false}) {
    MatchOptions o;
    o.use_displacement_model = model;
    const MatchResult r = match_traces(predicted, detected, o);
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(r.unmatched_predicted.size(), 20u);
    EXPECT_EQ(r.unmatched_detected.size(), 20u);
  }
}

TEST(MatchTraces, NonFiniteInputThrowsInputError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<PredictedTrace> good_p = {predicted_at(1, 1)};
  const std::vector<DetectedTrace> good_d = {detected_at(1, 1)};
  EXPECT_THROW(match_traces({predicted_at(nan, 1)}, good_d, {}), InputError);
  EXPECT_THROW(match_traces(good_p, {detected_at(1, nan)}, {}), InputError);
  EXPECT_THROW(match_traces({predicted_at(1, 1, inf)}, good_d, {}), InputError);
  EXPECT_THROW(match_traces(good_p, {detected_at(1, 1, nan)}, {}), InputError);
  DetectedTrace bad_sigma = detected_at(1, 1);
  bad_sigma.sigma_px = -1;
  EXPECT_THROW(match_traces(good_p, {bad_sigma}, {}), InputError);
  PredictedTrace bad_flux_sigma = predicted_at(1, 1);
  bad_flux_sigma.log10_flux_sigma = -0.1;
  EXPECT_THROW(match_traces({bad_flux_sigma}, good_d, {}), InputError);
  bad_flux_sigma.log10_flux_sigma = nan;
  EXPECT_THROW(match_traces({bad_flux_sigma}, good_d, {}), InputError);
  PredictedTrace bad_angle = predicted_at(1, 1);
  bad_angle.protrusion_angles_rad = {0.5, nan};
  EXPECT_THROW(match_traces({bad_angle}, good_d, {}), InputError);
  MatchOptions bad;
  bad.gate_px = 0;
  EXPECT_THROW(match_traces(good_p, good_d, bad), InputError);
  bad = {};
  bad.neighbours = -1;
  EXPECT_THROW(match_traces(good_p, good_d, bad), InputError);
  bad = {};
  bad.log10_flux_scale = nan;
  EXPECT_THROW(match_traces(good_p, good_d, bad), InputError);
  // The message names the function, the trace and the problem on one line.
  try {
    match_traces(good_p, {detected_at(1, 1), detected_at(nan, 2)}, {});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "match_traces: detected trace 1: pixel is not finite");
  }
}

// ---- The gate ----

TEST(MatchTraces, PairBeyondTheGateIsNeverMatched) {
  // Without the model: a pair just inside the gate is taken, just outside is not.
  MatchOptions plain;
  plain.use_displacement_model = false;
  plain.gate_px = 10;
  EXPECT_EQ(match_traces({predicted_at(0, 0)}, {detected_at(9.99, 0)}, plain).matches.size(), 1u);
  EXPECT_TRUE(match_traces({predicted_at(0, 0)}, {detected_at(10.01, 0)}, plain).matches.empty());

  // With the model: a grid of predictions all shifted by (7, 4) px, except trace 12, whose
  // detection lies a further gate + 1 px off. The shift explains the others exactly, so
  // trace 12's residual is gate + 1 and it must stay unmatched.
  MatchOptions o;
  o.gate_px = 6;
  std::vector<PredictedTrace> predicted;
  std::vector<DetectedTrace> detected;
  for (int k = 0; k < 25; ++k) {
    predicted.push_back(predicted_at(100 + 60 * (k % 5), 100 + 60 * (k / 5)));
    Eigen::Vector2d at = predicted.back().pixel + Eigen::Vector2d(7, 4);
    if (k == 12) at += Eigen::Vector2d(0, o.gate_px + 1);
    detected.push_back(detected_at(at.x(), at.y()));
  }
  const MatchResult r = match_traces(predicted, detected, o);
  EXPECT_EQ(r.matches.size(), 24u);
  EXPECT_EQ(r.unmatched_predicted, std::vector<int>{12});
  EXPECT_EQ(r.unmatched_detected, std::vector<int>{12});
}

TEST(MatchTraces, EveryMatchLiesWithinTheGateAfterTheModel) {
  // On the realistic layout with a gate tighter than the true residual spread of a few
  // pairs: whatever is returned obeys distance_px = |d - p - displacement| <= gate_px.
  const Layout layout = make_layout(31, {});
  for (double gate_px : {0.5, 2.0, 40.0}) {
    MatchOptions o;
    o.gate_px = gate_px;
    const MatchResult r = match_traces(layout.predicted, layout.detected, o);
    EXPECT_LE(r.effective_gate_px, gate_px);
    EXPECT_FALSE(r.matches.empty());
    for (const TraceMatch& match : r.matches) {
      const double residual =
          (layout.detected[match.detected].pixel - layout.predicted[match.predicted].pixel -
           r.displacement_px[match.predicted])
              .norm();
      EXPECT_NEAR(match.distance_px, residual, 1e-9);
      EXPECT_LE(residual, gate_px);
    }
  }
}

}  // namespace
}  // namespace facetlab::inverse
