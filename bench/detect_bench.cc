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

#include <algorithm>
#include <random>
#include <string>
#include <utility>

#include "forward/stone_file.h"
#include "forward/tracer.h"
#include "render/photo_renderer.h"
#include "rig/rig_json.h"
#include "vision/detect_photo.h"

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

// Detection error per photo class: the demo's chaton (testdata/demo, as cut and as it sat)
// traced once, photographed as each class, detected as `facetlab detect --black-level 16`
// does, and scored against the render truth. Traces counted: visible, flux >= 2e-4 of the
// laser's; "isolated" = no brighter trace within 6 px. Counters: recall (a detection within
// 3 px), median_px / p95_px (centre error of the isolated ones), z_rms (RMS of error /
// sigma_px per axis: 1 when sigma_px is honest) and false_5px (detections > 5 px from every
// visible trace).
struct PhotoClass {
  const char* name;
  double blur_px;
  int bits;
  double saturate_fraction;  // 0: the default exposure
  bool gaussian = false;     // Gaussian laser profile (1/e^2 radius = the footprint's)
};
constexpr PhotoClass kClasses[] = {
    {"soft 16-bit, blur 1.2", 1.2, 16, 0.0},
    {"demo 8-bit, blur 1.5", 1.5, 8, 0.0},
    {"sharp 8-bit, 70 % saturated", 0.0, 8, 0.7},
    {"sharp 16-bit, 70 % saturated", 0.0, 16, 0.7},
    {"blur 0.5, 8-bit, 50 % saturated", 0.5, 8, 0.5},
    {"blur 2, 8-bit, 90 % saturated", 2.0, 8, 0.9},
    {"Gaussian beam, sharp 8-bit, 70 % saturated", 0.0, 8, 0.7, true}};

struct DemoScene {
  facetlab::rig::Rig rig;
  facetlab::forward::Stone stone;
  facetlab::forward::Scene scene;
  facetlab::forward::TraceResult result;
};

const DemoScene& demo_scene() {
  static const DemoScene scene = [] {
    const std::string demo = std::string(FACETLAB_SOURCE_DIR) + "/testdata/demo/";
    DemoScene s;
    s.rig = facetlab::rig::read_rig_file(demo + "lab_plane_truth_pose.json");
    s.stone = facetlab::forward::read_stone_file(demo + "chaton_8mm_truth.json");
    s.scene = facetlab::rig::scene_for_rig(s.rig);
    facetlab::forward::TraceOptions options;
    options.record_tree = true;  // for the Gaussian profile's maps
    s.result = facetlab::forward::trace_scene(s.stone, s.scene, options);
    return s;
  }();
  return scene;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return -1;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(q * values.size()))];
}

void BM_DetectionErrorPerPhotoClass(benchmark::State& state) {
  const PhotoClass& photo_class = kClasses[state.range(0)];
  state.SetLabel(photo_class.name);
  const DemoScene& scene = demo_scene();
  facetlab::render::RenderOptions render;
  render.blur_sigma_px = photo_class.blur_px;
  render.ambient_e_per_px = 30;  // the CLI's lit lab
  if (photo_class.gaussian) {
    facetlab::render::BeamProfile profile;
    profile.kind = facetlab::render::BeamProfileKind::kGaussian;
    render.beam_profiles =
        facetlab::render::exit_beam_profiles(scene.stone, scene.scene, scene.result, profile);
  }
  facetlab::render::RenderedLight light =
      facetlab::render::render_light(scene.rig, scene.result, render);
  facetlab::render::SensorSettings sensor;
  sensor.bits = photo_class.bits;
  if (photo_class.saturate_fraction > 0) {
    sensor.exposure_s = facetlab::render::exposure_for_saturated_fraction(
        light, sensor, photo_class.saturate_fraction);
  }
  const facetlab::render::Photo photo =
      facetlab::render::photograph(std::move(light), render, sensor, 7);
  DetectOptions options;
  options.black_level_dn = sensor.black_level_dn;
  options.hole = hole_in_pixels(scene.rig);
  DetectionResult detected;
  for (auto _ : state) {
    detected = detect_traces(linearise(photo.image, {}, "bench"), options);
  }
  // The truth's traces, brightest first.
  std::vector<const facetlab::render::RenderedTrace*> truth;
  for (const auto& t : photo.light.traces) {
    if (t.visible && t.pixel) truth.push_back(&t);
  }
  std::sort(truth.begin(), truth.end(), [](auto a, auto b) { return a->flux_w > b->flux_w; });
  auto nearest = [&](const Eigen::Vector2d& p, const Trace** best) {
    double d = 1e300;
    for (const Trace& t : detected.traces) {
      const double e = (Eigen::Vector2d(t.u, t.v) - p).norm();
      if (e < d) {
        d = e;
        *best = &t;
      }
    }
    return d;
  };
  const double strong_w = 2e-4 * scene.result.energy.input_w;
  int strong = 0, found = 0;
  std::vector<double> errors;
  double z2 = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i]->flux_w < strong_w) continue;
    ++strong;
    const Trace* best = nullptr;
    const double d = nearest(*truth[i]->pixel, &best);
    if (d > 3) continue;
    ++found;
    bool isolated = true;
    for (std::size_t j = 0; j < i; ++j) {
      isolated = isolated && (*truth[j]->pixel - *truth[i]->pixel).norm() > 6;
    }
    if (!isolated) continue;
    errors.push_back(d);
    const double du = (best->u - truth[i]->pixel->x()) / best->sigma_px;
    const double dv = (best->v - truth[i]->pixel->y()) / best->sigma_px;
    z2 += du * du + dv * dv;
  }
  int false_detections = 0;
  for (const Trace& t : detected.traces) {
    double d = 1e300;
    for (const auto* truth_trace : truth) {
      d = std::min(d, (*truth_trace->pixel - Eigen::Vector2d(t.u, t.v)).norm());
    }
    false_detections += d > 5 ? 1 : 0;
  }
  state.counters["recall"] = strong > 0 ? static_cast<double>(found) / strong : 0;
  state.counters["median_px"] = quantile(errors, 0.5);
  state.counters["p95_px"] = quantile(errors, 0.95);
  state.counters["z_rms"] = errors.empty() ? 0 : std::sqrt(z2 / (2.0 * errors.size()));
  state.counters["false_5px"] = false_detections;
  state.counters["isolated"] = static_cast<double>(errors.size());
}
BENCHMARK(BM_DetectionErrorPerPhotoClass)
    ->DenseRange(0, 6)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
