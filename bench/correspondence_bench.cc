// match_traces on the first-round problem of a brilliant fit: 300 predicted traces in a 2000 x 2000
// image (a third of them in clusters of 10-20 px spacing), 400 detections (70 % of the
// predicted, displaced by a global shift plus a smooth field plus noise, the brightest
// saturated, and 190 spurious): the layout of the matcher's tests (tests/inverse/match_fixtures.h).

#include <benchmark/benchmark.h>

#include "inverse/correspondence.h"
#include "tests/inverse/match_fixtures.h"

namespace {

namespace testing = facetlab::inverse::testing;

void BM_MatchTraces300x400(benchmark::State& state) {
  testing::LayoutOptions layout_options;
  layout_options.spurious_fraction = 190.0 / 300.0;  // 210 true detections and 190 spurious
  const testing::Layout problem = testing::make_layout(7, layout_options);
  facetlab::inverse::MatchOptions options;
  options.use_displacement_model = state.range(0) != 0;
  std::size_t matched = 0;
  for (auto _ : state) {
    const auto result =
        facetlab::inverse::match_traces(problem.predicted, problem.detected, options);
    matched = result.matches.size();
    benchmark::DoNotOptimize(matched);
  }
  state.counters["matched"] = static_cast<double>(matched);
}
BENCHMARK(BM_MatchTraces300x400)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("displacement_model")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
