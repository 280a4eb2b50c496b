#include "inverse/displacement_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "inverse/correspondence.h"
#include "tests/inverse/match_fixtures.h"

namespace facetlab::inverse {
namespace {

using testing::kDnPerWatt;
using testing::Layout;
using testing::LayoutOptions;
using testing::make_layout;
using testing::score;
using testing::Score;

// ---- The realistic layout ----

TEST(MatchTraces, RealisticLayoutWith30PercentMissingAndSpurious) {
  // The matcher's requirement (robust to 30 % missing and 30 % spurious): >= 99 % of the
  // surviving true pairs found, <= 1 % of the returned matches wrong, on several seeds.
  int found = 0, wrong = 0, returned = 0, surviving = 0;
  for (std::uint32_t seed : {11u, 12u, 13u, 14u}) {
    const Layout layout = make_layout(seed, {});
    const MatchResult result = match_traces(layout.predicted, layout.detected, {});
    const Score s = score(layout, result);
    EXPECT_GE(s.found, 0.99 * layout.surviving) << "seed " << seed;
    EXPECT_LE(s.wrong, 0.01 * s.returned) << "seed " << seed;
    EXPECT_FALSE(result.local_model_rejected);
    // The vote lands near the mean displacement: global shift plus the field's mean,
    // which is within the field amplitude of it.
    EXPECT_LT((result.global_shift_px - Eigen::Vector2d(12, -9)).norm(), 5 * std::sqrt(2.0));
    // The flux scale: log10 of kDnPerWatt, up to the flux noise and saturated outliers.
    EXPECT_NEAR(result.log10_flux_scale, std::log10(kDnPerWatt), 0.05);
    std::printf(
        "seed %u: %d/%d true pairs found, %d wrong of %d returned; shift (%.2f, %.2f) px, "
        "residual sigma %.2f px, gate %.2f px\n",
        seed, s.found, layout.surviving, s.wrong, s.returned, result.global_shift_px.x(),
        result.global_shift_px.y(), result.residual_sigma_px, result.effective_gate_px);
    found += s.found, wrong += s.wrong, returned += s.returned, surviving += layout.surviving;
  }
  std::printf("all seeds: recall %.4f, wrong-match rate %.4f\n", double(found) / surviving,
              double(wrong) / returned);
}

TEST(MatchTraces, PlainGatedAssignmentFailsOnTheSameLayout) {
  // Why the displacement model exists: without it, the same layout loses many true pairs
  // or takes wrong ones (a spurious or neighbouring spot is nearer than the true one).
  const Layout layout = make_layout(11, {});
  MatchOptions o;
  o.use_displacement_model = false;
  const Score s = score(layout, match_traces(layout.predicted, layout.detected, o));
  EXPECT_TRUE(s.found < 0.99 * layout.surviving || s.wrong > 0.01 * s.returned)
      << s.found << " found, " << s.wrong << " wrong";
}

TEST(MatchTraces, IncoherentDisplacementsFallBackToTheGlobalShift) {
  // Every trace displaced independently, up to 20 px: neighbours say nothing about each
  // other (the case of a stone whose facets are each off on their own). The local model
  // leaves residuals beyond max_model_sigma_px and must be dropped; what remains is the
  // global shift, so the result equals the plain assignment of the predictions moved by
  // that shift (same gate, same flux scale).
  LayoutOptions lo;
  lo.field_amplitude_px = 0;
  lo.random_displacement_px = 20;
  const Layout layout = make_layout(41, lo);
  const MatchResult r = match_traces(layout.predicted, layout.detected, {});
  EXPECT_TRUE(r.local_model_rejected);
  EXPECT_GT(r.residual_sigma_px, MatchOptions{}.max_model_sigma_px);
  std::vector<PredictedTrace> moved = layout.predicted;
  for (PredictedTrace& p : moved) p.pixel += r.global_shift_px;
  MatchOptions plain;
  plain.use_displacement_model = false;
  plain.log10_flux_scale = r.log10_flux_scale;
  const MatchResult expected = match_traces(moved, layout.detected, plain);
  ASSERT_EQ(r.matches.size(), expected.matches.size());
  for (std::size_t k = 0; k < r.matches.size(); ++k) {
    EXPECT_EQ(r.matches[k].predicted, expected.matches[k].predicted);
    EXPECT_EQ(r.matches[k].detected, expected.matches[k].detected);
    EXPECT_NEAR(r.matches[k].cost, expected.matches[k].cost, 1e-9);
  }
  EXPECT_EQ(r.effective_gate_px, MatchOptions{}.gate_px);
}

// ---- Exact data ----

TEST(MatchTraces, ExactDataMatchesEveryPairExactly) {
  LayoutOptions lo;
  lo.missing_fraction = lo.spurious_fraction = 0;
  lo.global_shift_px.setZero();
  lo.field_amplitude_px = lo.noise_px = lo.flux_noise_decades = 0;
  const Layout layout = make_layout(21, lo);
  for (bool model : {true, false}) {
    MatchOptions o;
    o.use_displacement_model = model;
    const MatchResult result = match_traces(layout.predicted, layout.detected, o);
    ASSERT_EQ(result.matches.size(), layout.predicted.size());
    for (const TraceMatch& match : result.matches) {
      EXPECT_EQ(layout.truth[match.detected], match.predicted);
      EXPECT_LT(match.distance_px, 1e-9);
    }
    EXPECT_TRUE(result.unmatched_predicted.empty());
    EXPECT_TRUE(result.unmatched_detected.empty());
    EXPECT_LT(result.global_shift_px.norm(), 1e-9);
    // Unsaturated detections have flux = kDnPerWatt * flux_w exactly.
    EXPECT_NEAR(result.log10_flux_scale, std::log10(kDnPerWatt), 1e-9);
  }
}

TEST(MatchTraces, PureGlobalShiftIsRecoveredExactly) {
  // A pure shift of 25 px (more than the 10 px spacing in clusters), no noise: the model
  // is the shift itself, so every residual vanishes.
  LayoutOptions lo;
  lo.missing_fraction = lo.spurious_fraction = 0;
  lo.global_shift_px = {-20, 15};
  lo.field_amplitude_px = lo.noise_px = lo.flux_noise_decades = 0;
  const Layout layout = make_layout(22, lo);
  const MatchResult result = match_traces(layout.predicted, layout.detected, {});
  ASSERT_EQ(result.matches.size(), layout.predicted.size());
  for (const TraceMatch& match : result.matches) {
    EXPECT_EQ(layout.truth[match.detected], match.predicted);
    EXPECT_LT(match.distance_px, 1e-9);
  }
  EXPECT_LT((result.global_shift_px - lo.global_shift_px).norm(), 1e-9);
}

}  // namespace
}  // namespace facetlab::inverse
