#pragma once

// The demo photo's data (testdata/demo) and the scoring shared by the reconstruction
// benchmarks (bench/reconstruct_bench.cc): benchmark counters from a fit and its difference
// to the truth, and the tables printed after the benchmarks.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "forward/stone_file.h"
#include "inverse/correspondence.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"
#include "inverse/stone_comparison.h"
#include "rig/rig_json.h"
#include "tools/reconstruct_job.h"

namespace facetlab::bench {

inline std::string source_path(const std::string& relative) {
  return std::string(FACETLAB_SOURCE_DIR) + "/" + relative;
}

struct DemoData {
  forward::Stone cad;
  forward::Stone truth;
  rig::Rig rig;  // the nominal rig the fit is given
  forward::StonePose truth_pose;
};

inline const DemoData& demo() {
  static const DemoData data = [] {
    DemoData d;
    d.cad = forward::read_stone_file(source_path("testdata/demo/chaton_8mm_cad.json"));
    d.truth = forward::read_stone_file(source_path("testdata/demo/chaton_8mm_truth.json"));
    d.rig = rig::read_rig_file(source_path("testdata/rigs/lab_plane.json"));
    d.truth_pose =
        rig::read_rig_file(source_path("testdata/demo/lab_plane_truth_pose.json")).stone_pose;
    return d;
  }();
  return data;
}

// What `facetlab reconstruct` does with a photo (default detection settings).
inline std::vector<inverse::DetectedTrace> detect_demo_photo() {
  return cli::detect_in_photo(std::string(FACETLAB_SOURCE_DIR) + "/testdata/demo/chaton_photo.png",
                              demo().rig, cli::DetectionSettings{});
}

inline inverse::PhotoObservation demo_observation(std::vector<inverse::DetectedTrace> detected) {
  inverse::PhotoObservation observation;
  observation.name = "testdata/demo/chaton_photo.png";
  observation.rig = demo().rig;
  observation.detected = std::move(detected);
  return observation;
}

inline const inverse::PhotoObservation& demo_detections() {
  static const inverse::PhotoObservation observation = [] {
    cv::setNumThreads(1);
    return demo_observation(detect_demo_photo());
  }();
  return observation;
}

inline inverse::StoneDifference demo_difference(const inverse::ReconstructResult& fit) {
  return inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], demo().truth, demo().truth_pose);
}

inline void set_fit_counters(benchmark::State& state, const inverse::ReconstructResult& fit,
                             const inverse::StoneDifference& difference) {
  state.counters["worst_normal_deg"] = difference.worst_normal_deg;
  state.counters["rms_px"] = fit.rms_px;
  state.counters["matched"] = fit.matched;
  // 1: fit.status ok; 0: unreliable (inverse/fit_status.h). sigma_scale: the chi-square's
  // inflation of the sigmas (1: passed).
  state.counters["status_ok"] = fit.ok() ? 1 : 0;
  state.counters["sigma_scale"] = fit.chi_square.sigma_scale;
}

// The last demo-photo fit, for the per-facet table printed after the benchmarks.
inline std::optional<inverse::ReconstructResult>& last_demo_fit() {
  static std::optional<inverse::ReconstructResult> fit;
  return fit;
}

// The brilliant's facets the fit holds at the CAD (not determined by the photos), and the
// worst rig-frame normal error over the others.
inline void set_brilliant_counters(benchmark::State& state, const inverse::ReconstructResult& fit,
                                   const inverse::StoneDifference& difference) {
  set_fit_counters(state, fit, difference);
  int held = 0;
  double worst_determined_deg = 0.0;
  for (const inverse::FacetDifference& f : difference.facets) {
    bool normal_held = false;
    for (const inverse::FittedParameter& p : fit.parameters)
      normal_held |= !p.determined && p.name == f.name + ".slope_dev_deg";
    held += normal_held ? 1 : 0;
    if (!normal_held) worst_determined_deg = std::max(worst_determined_deg, f.normal_deg);
  }
  state.counters["held_normals"] = held;
  state.counters["worst_determined_deg"] = worst_determined_deg;
  state.counters["fit_s"] = fit.time_s;
}

// The demo fit facet by facet: the normals the photo pins down, and the distances it
// barely sees (rig frame, against the truth), with the fit's own standard deviations.
inline void print_demo_facets(const inverse::ReconstructResult& fit) {
  const inverse::StoneDifference difference = demo_difference(fit);
  std::printf(
      "\nDemo photo fit, facet by facet (rig frame, fitted - truth; sigma: the fit's own):\n");
  std::printf("%-10s %12s %12s %14s %14s %s\n", "facet", "normal_deg", "sigma_deg", "distance_um",
              "sigma_um", "distance");
  double sum_squares_um = 0.0;
  for (const inverse::FacetDifference& f : difference.facets) {
    const auto deviation =
        std::find_if(fit.deviations.begin(), fit.deviations.end(),
                     [&](const inverse::FacetDeviation& d) { return d.name == f.name; });
    const auto parameter = std::find_if(
        fit.parameters.begin(), fit.parameters.end(),
        [&](const inverse::FittedParameter& p) { return p.name == f.name + ".distance_mm"; });
    const bool held = parameter != fit.parameters.end() && !parameter->determined;
    std::printf("%-10s %12.4f %12.4f %14.1f %14.1f %s\n", f.name.c_str(), f.normal_deg,
                deviation != fit.deviations.end() ? deviation->normal_sigma_deg : NAN,
                1e3 * f.distance_mm,
                deviation != fit.deviations.end() ? 1e3 * deviation->distance_sigma_mm : NAN,
                held ? "held at CAD" : "fitted");
    sum_squares_um += 1e6 * f.distance_mm * f.distance_mm;
  }
  std::printf("worst normal %.4f deg, rms normal %.4f deg; worst distance %.1f um, rms %.1f um\n",
              difference.worst_normal_deg, difference.rms_normal_deg,
              1e3 * difference.worst_distance_mm,
              std::sqrt(sum_squares_um / std::max<std::size_t>(1, difference.facets.size())));
}

// The detector's own error on the demo photo: the truth's predicted traces (energy
// centroids, as the renderer computes them) against the detections, paired within 3 px by
// position alone. Split by the distance to the nearest other predicted trace, because
// overlapping traces pull each other's centroids.
inline void print_detector_errors() {
  const DemoData& d = demo();
  inverse::PredictionOptions prediction;
  prediction.limits = inverse::ReconstructOptions{}.trace_limits;
  prediction.min_flux_rel = inverse::ReconstructOptions{}.min_predicted_flux_rel;
  const std::vector<inverse::PredictedBeam> beams =
      inverse::predict_traces(d.truth, d.truth_pose, d.rig, prediction);
  std::vector<inverse::PredictedTrace> predicted;
  for (const inverse::PredictedBeam& b : beams) {
    inverse::PredictedTrace t;
    t.pixel = b.pixel;
    predicted.push_back(t);
  }
  inverse::MatchOptions match;
  match.gate_px = 3.0;
  match.flux_weight = 0.0;
  match.use_displacement_model = false;
  const inverse::MatchResult result =
      inverse::match_traces(predicted, demo_detections().detected, match);
  constexpr double kCrowdedPx = 15.0;  // a trace's light spreads over ~10 px on this rig
  std::vector<double> isolated, crowded;
  for (const inverse::TraceMatch& m : result.matches) {
    double nearest_px = INFINITY;
    for (std::size_t k = 0; k < predicted.size(); ++k)
      if (static_cast<int>(k) != m.predicted)
        nearest_px =
            std::min(nearest_px, (predicted[k].pixel - predicted[m.predicted].pixel).norm());
    const double error_px =
        (demo_detections().detected[m.detected].pixel - predicted[m.predicted].pixel).norm();
    (nearest_px < kCrowdedPx ? crowded : isolated).push_back(error_px);
  }
  auto rms = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x * x;
    return v.empty() ? NAN : std::sqrt(sum / v.size());
  };
  auto percentile = [](std::vector<double> v, double q) {
    if (v.empty()) return static_cast<double>(NAN);
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * (v.size() - 1))];
  };
  std::vector<double> all = isolated;
  all.insert(all.end(), crowded.begin(), crowded.end());
  std::printf(
      "\nDetector error on the demo photo (truth's predicted traces vs %zu detections, paired "
      "within 3 px):\n",
      demo_detections().detected.size());
  std::printf("%zu predicted, %zu paired: rms %.3f px, median %.3f px, 90th percentile %.3f px\n",
              predicted.size(), all.size(), rms(all), percentile(all, 0.5), percentile(all, 0.9));
  std::printf("  isolated (nearest other trace >= %.0f px): %zu, rms %.3f px\n", kCrowdedPx,
              isolated.size(), rms(isolated));
  std::printf("  crowded  (nearest other trace <  %.0f px): %zu, rms %.3f px\n", kCrowdedPx,
              crowded.size(), rms(crowded));
}

}  // namespace facetlab::bench
