// Trace detection on a 12-Mpx (4000 x 3000) 16-bit photo with 300 traces (a third of them
// saturated, some with streaks) over a glowing, vignetted screen. The target is < 0.5 s
// on one core for detect_traces + find_protrusions (linearisation included), as
// detect_photo runs them (the linear image consumed, its values becoming the residual).
//
// Every iteration touches fresh memory (the linear image, the residual, the flag planes:
// ~100 MB for 12 Mpx), as a `facetlab detect` run does. BM_FirstTouch48MB measures what
// first touching 48 MB (one 12-Mpx float plane) costs on the machine: on the shared
// development VM page faults are far dearer than on bare metal, and dominate the total.

#include <benchmark/benchmark.h>

#include <random>

#include "tests/vision/synthetic_photo.h"
#include "util/math.h"
#include "vision/protrusions.h"
#include "vision/trace_detector.h"

namespace {

using namespace facetlab::vision;

const cv::Mat& twelve_megapixel_photo() {
  static const cv::Mat photo = [] {
    testing::Camera c;
    c.width = 4000;
    c.height = 3000;
    c.gradient_e_per_px = 0.01;
    c.vignetting = 0.3;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> x(20, 3980), y(20, 2980), log_flux(3.5, 7.5),
        sigma(1.2, 3.0), angle(-facetlab::kPi, facetlab::kPi);
    std::vector<testing::Spot> spots;
    std::vector<testing::Streak> streaks;
    for (int i = 0; i < 300; ++i) {
      spots.push_back({x(rng), y(rng), std::pow(10.0, log_flux(rng)), sigma(rng)});
      if (i % 3 == 0) streaks.push_back({spots.back().u, spots.back().v, angle(rng), 100, 12, 1.2});
    }
    return testing::expose(c, testing::expected_electrons(c, spots, streaks), 2);
  }();
  return photo;
}

void BM_DetectTwelveMegapixels(benchmark::State& state) {
  const cv::Mat& photo = twelve_megapixel_photo();
  cv::setNumThreads(1);
  std::size_t traces = 0;
  for (auto _ : state) {
    LinearImage linear = linearise(photo, {}, "bench");
    const DetectionResult result = detect_traces(std::move(linear), {});
    const auto protrusions = find_protrusions(result, result.saturated, {});
    traces = result.traces.size();
    benchmark::DoNotOptimize(protrusions.data());
  }
  state.counters["traces"] = static_cast<double>(traces);
}
BENCHMARK(BM_DetectTwelveMegapixels)->Unit(benchmark::kMillisecond)->Iterations(5);

// The same, keeping the linear image (detect_traces(const LinearImage&): one more plane).
void BM_DetectTwelveMegapixelsKeepingImage(benchmark::State& state) {
  const cv::Mat& photo = twelve_megapixel_photo();
  cv::setNumThreads(1);
  for (auto _ : state) {
    const LinearImage linear = linearise(photo, {}, "bench");
    const DetectionResult result = detect_traces(linear, {});
    const auto protrusions = find_protrusions(result, linear.saturated, {});
    benchmark::DoNotOptimize(protrusions.data());
  }
}
BENCHMARK(BM_DetectTwelveMegapixelsKeepingImage)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_FirstTouch48MB(benchmark::State& state) {
  for (auto _ : state) {
    cv::Mat plane(3000, 4000, CV_32F);
    plane.setTo(1.0f);
    benchmark::DoNotOptimize(plane.data);
  }
}
BENCHMARK(BM_FirstTouch48MB)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
