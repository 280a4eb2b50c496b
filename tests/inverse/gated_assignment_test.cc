#include "inverse/gated_assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "inverse/correspondence.h"
#include "tests/inverse/match_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::documented_cost;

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

// ---- Optimality against exhaustive search ----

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

// The assignment itself, on edges given directly: p0 prefers d0, but taking p0-d1 and p1-d0
// (0.2 + 0.15) beats p0-d0 alone (0.1, and 1/2 for each of p1 and d1 unmatched); p2-d2, in
// a component of its own, is taken at any cost below 1; p3 has no edge.
TEST(GatedAssignment, SolvesEachComponentOptimally) {
  const std::vector<TraceEdge> edges = {{0, 0, 0.1}, {0, 1, 0.2}, {1, 0, 0.15}, {2, 2, 0.99}};
  std::vector<TraceMatch> matches = assign_gated_pairs(edges, 4, 3);
  std::sort(matches.begin(), matches.end(),
            [](const TraceMatch& a, const TraceMatch& b) { return a.predicted < b.predicted; });
  ASSERT_EQ(matches.size(), 3u);
  EXPECT_EQ(matches[0].predicted, 0);
  EXPECT_EQ(matches[0].detected, 1);
  EXPECT_EQ(matches[0].cost, 0.2);
  EXPECT_EQ(matches[1].predicted, 1);
  EXPECT_EQ(matches[1].detected, 0);
  EXPECT_EQ(matches[2].predicted, 2);
  EXPECT_EQ(matches[2].detected, 2);
  EXPECT_TRUE(assign_gated_pairs({}, 3, 3).empty());
}

}  // namespace
}  // namespace facetlab::inverse
