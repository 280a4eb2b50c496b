// Predicted traces (inverse::predict_traces) of stones with rounded edges (0.03 mm), on the
// lab rig.
//
// - BM_PredictTraces: time per prediction and per trace, with the analytic protrusions
//   (thesis ch. 8.3) and without (the target: at most 30 % more per trace).
// - BM_MatchWithProtrusions: a brilliant whose facets are off its CAD by up to 0.2 or 0.5 deg
//   (crowded: ~800 traces, half within 11 px of another), its true traces detected with
//   0.3 px centroid noise and protrusion directions 2 deg off; the CAD's prediction matched
//   to them at a 15 px gate, with the matcher's protrusion term and without. Counted:
//   matches whose detection is the same beam (path and events), and wrong ones.

#include <benchmark/benchmark.h>

#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "inverse/correspondence.h"
#include "inverse/prediction.h"
#include "tests/inverse/fit_fixtures.h"

namespace {

using namespace facetlab;
namespace testing = facetlab::inverse::testing;

forward::Stone rounded(forward::Stone stone) {
  stone.edges = forward::EdgeRounding{0.03, {}};
  return stone;
}

void BM_PredictTraces(benchmark::State& state, bool brilliant) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone stone =
      rounded(brilliant ? testing::brilliant_8mm() : testing::chaton_8mm());
  inverse::PredictionOptions options;
  options.protrusions = state.range(0) != 0;
  std::size_t traces = 0;
  for (auto _ : state) {
    const auto beams = inverse::predict_traces(stone, rig.stone_pose, rig, options);
    traces = beams.size();
    benchmark::DoNotOptimize(traces);
  }
  state.counters["traces"] = static_cast<double>(traces);
  state.counters["per_trace"] = benchmark::Counter(
      static_cast<double>(traces),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_PredictTraces, chaton, false)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("protrusions")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PredictTraces, brilliant, true)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("protrusions")
    ->Unit(benchmark::kMillisecond);

using PathKey = std::pair<std::vector<int>, std::string>;

void BM_MatchWithProtrusions(benchmark::State& state) {
  const rig::Rig rig = testing::lab_rig();
  const forward::Stone cad = rounded(testing::brilliant_8mm());
  const forward::Stone truth = testing::perturbed(cad, 0.01 * state.range(1), 0.01, 31);
  const auto true_beams = inverse::predict_traces(truth, rig.stone_pose, rig, {});
  const auto cad_beams = inverse::predict_traces(cad, rig.stone_pose, rig, {});
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<inverse::DetectedTrace> detected;
  std::vector<PathKey> detected_key;
  for (const auto& b : true_beams) {
    inverse::DetectedTrace d;
    d.pixel = b.pixel + 0.3 * Eigen::Vector2d(noise(rng), noise(rng));
    d.flux = b.flux_w * 3.7e7;
    for (double a : b.protrusion_angles_rad)
      d.protrusion_angles_rad.push_back(a + 0.035 * noise(rng));
    detected.push_back(d);
    detected_key.push_back({b.path, b.events});
  }
  std::vector<inverse::PredictedTrace> predicted;
  for (const auto& b : cad_beams) {
    inverse::PredictedTrace p;
    p.pixel = b.pixel;
    p.flux_w = b.flux_w;
    p.protrusion_angles_rad = b.protrusion_angles_rad;
    predicted.push_back(p);
  }
  inverse::MatchOptions options;
  options.gate_px = 15;
  options.protrusion_weight = state.range(0) != 0 ? inverse::MatchOptions{}.protrusion_weight : 0;
  inverse::MatchResult result;
  for (auto _ : state) {
    result = inverse::match_traces(predicted, detected, options);
    benchmark::DoNotOptimize(result.matches.data());
  }
  int right = 0, wrong = 0;
  for (const inverse::TraceMatch& m : result.matches) {
    const auto& b = cad_beams[m.predicted];
    (detected_key[m.detected] == PathKey{b.path, b.events} ? right : wrong) += 1;
  }
  state.counters["predicted"] = static_cast<double>(predicted.size());
  state.counters["detected"] = static_cast<double>(detected.size());
  state.counters["right"] = right;
  state.counters["wrong"] = wrong;
}
BENCHMARK(BM_MatchWithProtrusions)
    ->ArgsProduct({{0, 1}, {20, 50}})
    ->ArgNames({"protrusion_term", "facets_off_cdeg"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
