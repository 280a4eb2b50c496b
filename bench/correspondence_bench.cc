// match_traces on the first-round problem of a brilliant fit: 300 predicted traces in a 2000 x 2000
// image (a third of them in clusters of 10-20 px spacing), 400 detections (70 % of the
// predicted, displaced by a global shift plus a smooth field plus noise, and 190 spurious).

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "inverse/correspondence.h"

namespace {

using facetlab::inverse::DetectedTrace;
using facetlab::inverse::PredictedTrace;

struct Problem {
  std::vector<PredictedTrace> predicted;
  std::vector<DetectedTrace> detected;
};

Problem make_problem(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  Problem out;
  auto far_enough = [&](const Eigen::Vector2d& x) {
    for (const PredictedTrace& p : out.predicted)
      if ((p.pixel - x).norm() < 10) return false;
    return true;
  };
  auto add = [&](const Eigen::Vector2d& x) {
    PredictedTrace p;
    p.pixel = x;
    p.flux_w = std::pow(10.0, -6 + 4 * unit(rng));
    out.predicted.push_back(p);
  };
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector2d centre(200 + 1600 * unit(rng), 200 + 1600 * unit(rng));
    for (int placed = 0, tries = 0; placed < 15 && tries < 10000; ++tries) {
      const double r = 35 * std::sqrt(unit(rng)), phi = 2 * M_PI * unit(rng);
      const Eigen::Vector2d x = centre + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      if (far_enough(x)) add(x), ++placed;
    }
  }
  while (out.predicted.size() < 300) {
    const Eigen::Vector2d x(50 + 1900 * unit(rng), 50 + 1900 * unit(rng));
    if (far_enough(x)) add(x);
  }
  for (const PredictedTrace& p : out.predicted) {
    if (unit(rng) < 0.3) continue;
    const double x = M_PI * p.pixel.x() / 2000, y = M_PI * p.pixel.y() / 2000;
    DetectedTrace d;
    d.pixel = p.pixel + Eigen::Vector2d(12, -9) +
              5 * Eigen::Vector2d(std::cos(x + 0.4 * y), std::sin(y - 0.3 * x)) +
              0.3 * Eigen::Vector2d(gauss(rng), gauss(rng));
    d.flux = 2e6 * p.flux_w * std::pow(10.0, 0.1 * gauss(rng));
    out.detected.push_back(d);
  }
  while (out.detected.size() < 400) {
    DetectedTrace d;
    d.pixel = {2000 * unit(rng), 2000 * unit(rng)};
    d.flux = 2e6 * std::pow(10.0, -6 + 4 * unit(rng));
    out.detected.push_back(d);
  }
  return out;
}

void BM_MatchTraces300x400(benchmark::State& state) {
  const Problem problem = make_problem(7);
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
