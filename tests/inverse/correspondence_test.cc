#include "inverse/correspondence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numeric>
#include <random>

#include "util/error.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// ---- The documented pair cost, written out independently of the implementation ----

double wrapped_rad(double a) {
  return std::fabs(std::remainder(a, 2 * kPi));
}

double mean_nearest_angle_rad(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (double x : a) {
    double best = kPi;
    for (double y : b) best = std::min(best, wrapped_rad(x - y));
    sum += best;
  }
  for (double y : b) {
    double best = kPi;
    for (double x : a) best = std::min(best, wrapped_rad(x - y));
    sum += best;
  }
  return sum / static_cast<double>(a.size() + b.size());
}

// correspondence.h, step 5: (r / gate)^2 + flux_weight dlog10^2 + protrusion_weight dangle^2.
double documented_cost(const PredictedTrace& p, const DetectedTrace& d, double residual_px,
                       double gate_px, double log10_scale, const MatchOptions& o) {
  double cost = (residual_px / gate_px) * (residual_px / gate_px);
  if (p.flux_w > 0 && d.flux > 0) {
    double delta = std::log10(d.flux / p.flux_w) - log10_scale;
    if (d.saturated && delta < 0) delta = 0;
    cost += o.flux_weight * delta * delta;
  }
  if (!p.protrusion_angles_rad.empty() && !d.protrusion_angles_rad.empty()) {
    const double a = mean_nearest_angle_rad(p.protrusion_angles_rad, d.protrusion_angles_rad);
    cost += o.protrusion_weight * a * a;
  }
  return cost;
}

// Objective of a partial assignment: matched costs plus 1/2 per unmatched trace on either
// side (the dummy cost), i.e. sum over matches of (cost - 1) + (n + m) / 2.
struct BruteForce {
  const std::vector<std::vector<double>>* cost;  // +inf: outside the gate
  std::vector<bool> used;
  double best = std::numeric_limits<double>::infinity();

  void search(std::size_t i, double partial) {
    if (i == cost->size()) {
      best = std::min(best, partial);
      return;
    }
    search(i + 1, partial);  // predicted i unmatched
    for (std::size_t j = 0; j < used.size(); ++j) {
      if (used[j] || !std::isfinite((*cost)[i][j])) continue;
      used[j] = true;
      search(i + 1, partial + (*cost)[i][j] - 1);
      used[j] = false;
    }
  }
};

// ---- (a) optimality against exhaustive search ----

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

TEST(MatchTraces, HungarianEqualsExhaustiveSearchOnSmallProblems) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> position(0, 60), unit(0, 1), angle(-kPi, kPi);
  std::uniform_int_distribution<int> size(0, 7), angle_count(0, 2);
  int problems_with_matches = 0, problems_with_a_choice = 0;
  for (int trial = 0; trial < 160; ++trial) {
    MatchOptions o;
    o.use_displacement_model = false;
    o.gate_px = 25;  // within a 60 px box: most traces compete for several partners
    o.log10_flux_scale = 0.3;
    // Every fourth problem on distances alone, the rest with every cost term.
    if (trial % 4 == 0) o.flux_weight = o.protrusion_weight = 0;
    std::vector<PredictedTrace> predicted(size(rng));
    std::vector<DetectedTrace> detected(size(rng));
    for (PredictedTrace& p : predicted) {
      p.pixel = {position(rng), position(rng)};
      p.flux_w = std::pow(10.0, -3 - 2 * unit(rng));
      for (int k = angle_count(rng); k > 0; --k) p.protrusion_angles_rad.push_back(angle(rng));
    }
    for (DetectedTrace& d : detected) {
      d.pixel = {position(rng), position(rng)};
      d.flux = std::pow(10.0, -2.7 - 2 * unit(rng));
      d.saturated = unit(rng) < 0.2;
      for (int k = angle_count(rng); k > 0; --k) d.protrusion_angles_rad.push_back(angle(rng));
    }
    std::vector<std::vector<double>> cost(
        predicted.size(),
        std::vector<double>(detected.size(), std::numeric_limits<double>::infinity()));
    for (std::size_t i = 0; i < predicted.size(); ++i)
      for (std::size_t j = 0; j < detected.size(); ++j) {
        const double r = (detected[j].pixel - predicted[i].pixel).norm();
        if (r <= o.gate_px) cost[i][j] = documented_cost(predicted[i], detected[j], r, 25, 0.3, o);
      }
    BruteForce brute{&cost, std::vector<bool>(detected.size(), false)};
    brute.search(0, 0);

    const MatchResult result = match_traces(predicted, detected, o);
    double objective = 0;
    std::vector<int> seen_detected;
    for (const TraceMatch& match : result.matches) {
      ASSERT_TRUE(std::isfinite(cost[match.predicted][match.detected])) << "outside the gate";
      EXPECT_NEAR(match.cost, cost[match.predicted][match.detected], 1e-12);
      EXPECT_NEAR(match.distance_px,
                  (detected[match.detected].pixel - predicted[match.predicted].pixel).norm(),
                  1e-12);
      objective += match.cost - 1;
      seen_detected.push_back(match.detected);
    }
    std::sort(seen_detected.begin(), seen_detected.end());
    EXPECT_TRUE(std::adjacent_find(seen_detected.begin(), seen_detected.end()) ==
                seen_detected.end());
    EXPECT_EQ(result.matches.size() + result.unmatched_predicted.size(), predicted.size());
    EXPECT_EQ(result.matches.size() + result.unmatched_detected.size(), detected.size());
    // Integer costs resolve 2^-20 of the gate cost; 14 rows round at most 14 times.
    EXPECT_NEAR(objective, brute.best, 14.0 / (1 << 20)) << "trial " << trial;
    problems_with_matches += !result.matches.empty();
    problems_with_a_choice += result.matches.size() >= 2;
  }
  // The sample really exercises the assignment (not only empty or trivial problems).
  EXPECT_GT(problems_with_matches, 100);
  EXPECT_GT(problems_with_a_choice, 60);
}

// ---- A realistic layout: clusters, four decades of flux, coherent displacement ----

struct Layout {
  std::vector<PredictedTrace> predicted;
  std::vector<DetectedTrace> detected;
  std::vector<int> truth;  // per detected: its predicted trace, -1 for spurious
  int surviving = 0;       // predicted traces that have a detection
};

struct LayoutOptions {
  double missing_fraction = 0.3;
  double spurious_fraction = 0.3;
  Eigen::Vector2d global_shift_px{12, -9};  // |.| = 15 px
  double field_amplitude_px = 5;            // each component varies by 2 x 5 px across
  double noise_px = 0.3;
  double flux_noise_decades = 0.1;
  double random_displacement_px = 0;  // per trace, independent, uniform in a disc
};

constexpr double kImagePx = 2000;
constexpr double kDnPerWatt = 2e6;  // the detected flux unit differs from the predicted

// Smooth field: per-region shifts, each component varying by ~2 * amplitude across.
Eigen::Vector2d field_px(const Eigen::Vector2d& pixel, double amplitude_px) {
  const double x = kPi * pixel.x() / kImagePx, y = kPi * pixel.y() / kImagePx;
  return amplitude_px * Eigen::Vector2d(std::cos(x + 0.4 * y), std::sin(y - 0.3 * x));
}

Layout make_layout(std::uint32_t seed, const LayoutOptions& lo) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  Layout out;
  constexpr double kMinSpacingPx = 10;
  auto far_enough = [&](const Eigen::Vector2d& x) {
    for (const PredictedTrace& p : out.predicted)
      if ((p.pixel - x).norm() < kMinSpacingPx) return false;
    return true;
  };
  auto add = [&](const Eigen::Vector2d& x) {
    PredictedTrace p;
    p.pixel = x;
    p.flux_w = std::pow(10.0, -6 + 4 * unit(rng));  // log-uniform over 4 decades
    out.predicted.push_back(p);
  };
  // 8 clusters of 15 traces within 35 px (spacing 10-20 px), then 180 scattered.
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector2d centre(200 + 1600 * unit(rng), 200 + 1600 * unit(rng));
    for (int placed = 0, tries = 0; placed < 15 && tries < 10000; ++tries) {
      const double r = 35 * std::sqrt(unit(rng)), phi = 2 * kPi * unit(rng);
      const Eigen::Vector2d x = centre + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      if (far_enough(x)) add(x), ++placed;
    }
  }
  while (out.predicted.size() < 300) {
    const Eigen::Vector2d x(50 + 1900 * unit(rng), 50 + 1900 * unit(rng));
    if (far_enough(x)) add(x);
  }

  std::vector<int> order(out.predicted.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const int missing = static_cast<int>(std::lround(lo.missing_fraction * 300));
  for (std::size_t k = missing; k < order.size(); ++k) {
    const PredictedTrace& p = out.predicted[order[k]];
    DetectedTrace d;
    d.pixel = p.pixel + lo.global_shift_px + field_px(p.pixel, lo.field_amplitude_px) +
              lo.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
    if (lo.random_displacement_px > 0) {
      const double r = lo.random_displacement_px * std::sqrt(unit(rng)), phi = 2 * kPi * unit(rng);
      d.pixel += r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    }
    d.sigma_px = 0.1;
    d.flux = kDnPerWatt * p.flux_w * std::pow(10.0, lo.flux_noise_decades * gauss(rng));
    if (d.flux > kDnPerWatt * std::pow(10.0, -2.4)) {
      d.saturated = true;  // the brightest ~15 %: clipped, flux underestimated
      d.flux *= 0.4 + 0.6 * unit(rng);
    }
    out.detected.push_back(d);
    out.truth.push_back(order[k]);
  }
  out.surviving = static_cast<int>(out.detected.size());
  const int spurious = static_cast<int>(std::lround(lo.spurious_fraction * 300));
  for (int k = 0; k < spurious; ++k) {
    DetectedTrace d;
    d.pixel = {kImagePx * unit(rng), kImagePx * unit(rng)};
    d.sigma_px = 0.1;
    d.flux = kDnPerWatt * std::pow(10.0, -6 + 4 * unit(rng));
    out.detected.push_back(d);
    out.truth.push_back(-1);
  }
  // Shuffle the detections so that index order says nothing.
  std::vector<int> perm(out.detected.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  Layout shuffled = out;
  for (std::size_t k = 0; k < perm.size(); ++k) {
    shuffled.detected[k] = out.detected[perm[k]];
    shuffled.truth[k] = out.truth[perm[k]];
  }
  return shuffled;
}

struct Score {
  int found = 0, wrong = 0, returned = 0;
};

Score score(const Layout& layout, const MatchResult& result) {
  Score s;
  for (const TraceMatch& match : result.matches) {
    ++s.returned;
    if (layout.truth[match.detected] == match.predicted)
      ++s.found;
    else
      ++s.wrong;
  }
  return s;
}

// ---- (b) the realistic layout ----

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

// ---- (c) exact data ----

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

// ---- (d) degenerate inputs ----

PredictedTrace predicted_at(double u, double v, double flux_w = 1e-3) {
  PredictedTrace p;
  p.pixel = {u, v};
  p.flux_w = flux_w;
  return p;
}

DetectedTrace detected_at(double u, double v, double flux = 1e3) {
  DetectedTrace d;
  d.pixel = {u, v};
  d.flux = flux;
  return d;
}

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

// ---- (e) the gate ----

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
