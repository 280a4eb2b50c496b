// The reconstruction (inverse::reconstruct), timed and scored against the truth.
//
// - BM_Chaton_FromDemoPhoto: detection + fit of testdata/demo/chaton_photo.png (2000 x 2000,
//   a rendered photo of a perturbed chaton; testdata/demo/README.md). Target: < 2 s on one
//   core. Scored against testdata/demo/chaton_8mm_truth.json at the pose of
//   testdata/demo/lab_plane_truth_pose.json, in the rig frame (the frame a photo measures,
//   inverse/gauge.h).
// - BM_ChatonFit_Synthetic: the fit alone, on detections made from the truth's predicted
//   traces (0.1 px noise, 30 % missing, 30 % spurious), the case of the reconstruct test.
// - BM_Trade_*: fit time and error against the tracer's depth and flux cut-off, the
//   matcher's flux cut-off and the solver tolerances, on the demo photo's detections
//   (detected once, outside the timed loop).
// - BM_Basin: the share of 8 seeds whose worst rig-frame facet normal error is < 0.02 deg,
//   for facets perturbed by up to 0.25 ... 1.5 deg and the stone tilted by as much.
// - BM_CutModel_*: the cut model (--model cut) on stones cut true to a design that is not
//   the CAD's, chaton and brilliant; and on the demo photo, whose facets are off one by one.
// - BM_TierModel_Synthetic: the tier model (--model tiers) on the same stones.
// - BM_CutThenFacets_Synthetic: a brilliant off its CAD as a whole and facet by facet, with
//   free facets from the CAD and with cut+facets.
// - BM_LaserTilt_Synthetic: photos taken with the laser off the rig's direction, fitted
//   with and without the laser's tilt among the nuisances (--prior-laser-deg).
// - BM_Brilliant_Synthetic: the round brilliant (57 facets) from the CAD, facets off by up
//   to 0.2 ... 0.5 deg, from one photo, two, three and four (the stone turned 22.5 deg
//   between them; three seeds, six with three and four photos): the worst facet error, over all
//   facets and over those the fit says the photos determine, and how many normals it holds at the
//   CAD.
//
// After the tables come the demo fit's per-facet errors (normals and distances, with the
// fit's own sigmas) and the detector's centroid errors on the demo photo (isolated and
// crowded traces), which docs/reconstruction.md quotes.
// Every fit runs on one thread (Ceres num_threads = 1, cv::setNumThreads(1)).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include "forward/cuts.h"
#include "forward/stone_file.h"
#include "inverse/correspondence.h"
#include "inverse/laser_tilt.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"
#include "inverse/stone_comparison.h"
#include "rig/rig_json.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/atomic_file.h"
#include "util/error.h"

#include "tools/reconstruct_job.h"

namespace {

using namespace facetlab;
using inverse::ReconstructOptions;
using inverse::ReconstructResult;

// The basin's success criterion: the chaton accuracy target (every facet within 0.02 deg).
constexpr double kSuccessDeg = 0.02;

std::string source_path(const std::string& relative) {
  return std::string(FACETLAB_SOURCE_DIR) + "/" + relative;
}

struct DemoData {
  forward::Stone cad;
  forward::Stone truth;
  rig::Rig rig;  // the nominal rig the fit is given
  forward::StonePose truth_pose;
};

const DemoData& demo() {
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
std::vector<inverse::DetectedTrace> detect_demo_photo() {
  return cli::detect_in_photo(std::string(FACETLAB_SOURCE_DIR) + "/testdata/demo/chaton_photo.png",
                              demo().rig, cli::DetectionSettings{});
}

inverse::PhotoObservation demo_observation(std::vector<inverse::DetectedTrace> detected) {
  inverse::PhotoObservation observation;
  observation.name = "testdata/demo/chaton_photo.png";
  observation.rig = demo().rig;
  observation.detected = std::move(detected);
  return observation;
}

const inverse::PhotoObservation& demo_detections() {
  static const inverse::PhotoObservation observation = [] {
    cv::setNumThreads(1);
    return demo_observation(detect_demo_photo());
  }();
  return observation;
}

inverse::StoneDifference demo_difference(const ReconstructResult& fit) {
  return inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], demo().truth, demo().truth_pose);
}

void set_fit_counters(benchmark::State& state, const ReconstructResult& fit,
                      const inverse::StoneDifference& difference) {
  state.counters["worst_normal_deg"] = difference.worst_normal_deg;
  state.counters["rms_px"] = fit.rms_px;
  state.counters["matched"] = fit.matched;
}

// The last demo-photo fit, for the per-facet table printed after the benchmarks.
std::optional<ReconstructResult>& last_demo_fit() {
  static std::optional<ReconstructResult> fit;
  return fit;
}

void BM_Chaton_FromDemoPhoto(benchmark::State& state) {
  cv::setNumThreads(1);
  const DemoData& d = demo();
  double detect_s = 0.0, fit_s = 0.0;
  std::size_t detected = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    inverse::PhotoObservation observation = demo_observation(detect_demo_photo());
    const auto t1 = std::chrono::steady_clock::now();
    ReconstructResult fit = inverse::reconstruct(d.cad, {observation}, ReconstructOptions{});
    const auto t2 = std::chrono::steady_clock::now();
    detect_s += std::chrono::duration<double>(t1 - t0).count();
    fit_s += std::chrono::duration<double>(t2 - t1).count();
    detected = observation.detected.size();
    last_demo_fit() = std::move(fit);
  }
  const inverse::StoneDifference difference = demo_difference(*last_demo_fit());
  set_fit_counters(state, *last_demo_fit(), difference);
  state.counters["detected"] = static_cast<double>(detected);
  state.counters["detect_s"] = detect_s / state.iterations();
  state.counters["fit_s"] = fit_s / state.iterations();
  state.counters["worst_distance_um"] = 1e3 * difference.worst_distance_mm;
}
BENCHMARK(BM_Chaton_FromDemoPhoto)->Unit(benchmark::kMillisecond)->Iterations(3);

// The reconstruct test's case (tests/inverse/reconstruct_test.cc): facets off by up to
// 0.5 deg and 20 um, tilt 0.5 deg, ~58 um off-centre.
void BM_ChatonFit_Synthetic(benchmark::State& state) {
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::Stone cad = inverse::testing::chaton_8mm();
  const forward::Stone truth = inverse::testing::perturbed(cad, 0.5, 0.02, 11);
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, 0.5, 70.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const inverse::testing::SyntheticPhoto photo =
      inverse::testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 5);
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(cad, {photo.observation}, ReconstructOptions{});
  set_fit_counters(state, fit,
                   inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose));
  state.counters["true_traces"] = photo.true_traces;
}
BENCHMARK(BM_ChatonFit_Synthetic)->Unit(benchmark::kMillisecond)->Iterations(3);

// One fit of the demo photo's detections with changed options, timed and scored.
void run_trade(benchmark::State& state, const ReconstructOptions& options) {
  const inverse::PhotoObservation& observation = demo_detections();
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(demo().cad, {observation}, options);
  set_fit_counters(state, fit, demo_difference(fit));
}

void BM_Trade_MaxDepth(benchmark::State& state) {
  ReconstructOptions options;
  options.trace_limits.max_depth = static_cast<int>(state.range(0));
  run_trade(state, options);
}
BENCHMARK(BM_Trade_MaxDepth)
    ->Arg(6)
    ->Arg(8)
    ->Arg(12)
    ->ArgName("max_depth")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Argument: -log10 of trace_limits.min_flux_rel (the tracer's cut-off).
void BM_Trade_MinFluxRel(benchmark::State& state) {
  ReconstructOptions options;
  options.trace_limits.min_flux_rel = std::pow(10.0, -static_cast<double>(state.range(0)));
  run_trade(state, options);
}
BENCHMARK(BM_Trade_MinFluxRel)
    ->Arg(3)
    ->Arg(5)
    ->Arg(7)
    ->ArgName("neg_log10")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Argument: -log10 of min_predicted_flux_rel (the dimmest predicted trace matched).
void BM_Trade_MinPredictedFluxRel(benchmark::State& state) {
  ReconstructOptions options;
  options.min_predicted_flux_rel = std::pow(10.0, -static_cast<double>(state.range(0)));
  run_trade(state, options);
}
BENCHMARK(BM_Trade_MinPredictedFluxRel)
    ->Arg(3)
    ->Arg(4)
    ->ArgName("neg_log10")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Arguments: -log10 of function_tolerance; whether parameter_tolerance is set to the same
// value (0: it stays at its default, 1e-10).
void BM_Trade_SolverTolerance(benchmark::State& state) {
  ReconstructOptions options;
  options.function_tolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  if (state.range(1) != 0) options.parameter_tolerance = options.function_tolerance;
  run_trade(state, options);
}
BENCHMARK(BM_Trade_SolverTolerance)
    ->Args({10, 0})
    ->Args({6, 0})
    ->Args({6, 1})
    ->ArgNames({"neg_log10_ftol", "ptol_too"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The worst rig-frame normal error of one basin trial; +inf when the fit gives up.
double basin_trial(const forward::Stone& cad, const rig::Rig& rig, double max_deg, unsigned seed) {
  const forward::Stone truth = inverse::testing::perturbed(cad, max_deg, 0.02, 100 + seed);
  // Tilt and offset directions differ per seed; the offset is always 50 um.
  const double azimuth_deg = 47.0 * seed;
  const double offset_azimuth_rad = 1.3 * seed + 0.4;
  const Eigen::Vector3d offset_mm(0.05 * std::cos(offset_azimuth_rad),
                                  0.05 * std::sin(offset_azimuth_rad), 0.0);
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, max_deg, azimuth_deg, offset_mm);
  const inverse::testing::SyntheticPhoto photo =
      inverse::testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 200 + seed);
  try {
    const ReconstructResult fit = inverse::reconstruct(cad, {photo.observation}, {});
    return inverse::testing::worst_rig_normal_error_deg(fit, truth, pose);
  } catch (const InputError&) {
    return INFINITY;
  }
}

// Argument: the largest facet perturbation (and the stone's tilt), in 0.01 deg.
void BM_Basin(benchmark::State& state) {
  constexpr unsigned kSeeds = 8;
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::Stone cad = inverse::testing::chaton_8mm();
  const double max_deg = 0.01 * static_cast<double>(state.range(0));
  std::vector<double> worst_deg;
  for (auto _ : state) {
    worst_deg.clear();
    for (unsigned seed = 1; seed <= kSeeds; ++seed)
      worst_deg.push_back(basin_trial(cad, rig, max_deg, seed));
  }
  std::sort(worst_deg.begin(), worst_deg.end());
  const auto successes =
      std::count_if(worst_deg.begin(), worst_deg.end(), [](double e) { return e < kSuccessDeg; });
  state.counters["success_fraction"] = static_cast<double>(successes) / kSeeds;
  state.counters["median_worst_deg"] = 0.5 * (worst_deg[kSeeds / 2 - 1] + worst_deg[kSeeds / 2]);
  state.counters["max_worst_deg"] = worst_deg.back();
}
BENCHMARK(BM_Basin)
    ->Arg(25)
    ->Arg(50)
    ->Arg(75)
    ->Arg(100)
    ->Arg(150)
    ->ArgName("max_centideg")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The brilliant's facets the fit holds at the CAD (not determined by the photos), and the
// worst rig-frame normal error over the others.
void set_brilliant_counters(benchmark::State& state, const ReconstructResult& fit,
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

// The round brilliant (57 facets) from its CAD, facets off by up to 0.2 ... 0.5 deg and
// 20 um, from one to four photos (docs/reconstruction.md, "The round brilliant").
// Arguments: the perturbation (centidegrees), the seed, the number of photos.
void BM_Brilliant_Synthetic(benchmark::State& state) {
  const inverse::testing::BrilliantCase c = inverse::testing::brilliant_case(
      0.01 * static_cast<double>(state.range(0)), static_cast<unsigned>(state.range(1)),
      static_cast<int>(state.range(2)));
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(c.cad, c.photos, ReconstructOptions{});
  set_brilliant_counters(state, fit,
                         inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], c.truth, c.pose));
  state.counters["true_traces"] = c.true_traces;
}
BENCHMARK(BM_Brilliant_Synthetic)
    ->ArgsProduct({{20, 30, 40, 50}, {1, 2, 3}, {1}})
    ->ArgsProduct({{40, 50}, {1, 2, 3}, {2}})
    ->ArgsProduct({{40, 50}, {1, 2, 3, 4, 5, 6}, {3, 4}})
    ->ArgNames({"max_centideg", "seed", "photos"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The cut model (--model cut, inverse/cut_model.h) on a stone cut true to a design that is
// not the CAD's (chaton: crown +0.35 deg, pavilion -0.3 deg, table +1.2 %, girdle +30 um;
// brilliant: crown +0.4 deg, pavilion -0.25 deg, table -1 %, star +2 %, lower half -1.5 %,
// girdle +30 um), tilted 0.4 deg and 45 um off centre at an azimuth set by the seed;
// synthetic detections (0.1 px, 30 % missing, 30 % spurious). worst_value_z: the largest
// |fitted - true| / sigma over the cut values.
void BM_CutModel_Synthetic(benchmark::State& state) {
  const bool brilliant = state.range(0) == 1;
  const unsigned seed = static_cast<unsigned>(state.range(1));
  const forward::Stone cad =
      brilliant ? inverse::testing::brilliant_8mm() : inverse::testing::chaton_8mm();
  const std::map<std::string, double> true_cut = brilliant
                                                     ? inverse::testing::brilliant_off_cad_cut()
                                                     : inverse::testing::chaton_off_cad_cut();
  const forward::Stone truth = forward::make_cut(cad.cut->type, true_cut, cad.material);
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, 0.4, 50.0 * seed, Eigen::Vector3d(0.04, 0.02, 0.0));
  const auto photo = inverse::testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, seed);
  ReconstructOptions options;
  options.model = inverse::StoneModel::kCut;
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(cad, {photo.observation}, options);
  set_fit_counters(state, fit,
                   inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose));
  double worst_z = 0.0;
  for (const inverse::FittedParameter& p : fit.parameters)
    if (p.name.rfind("cut.", 0) == 0)
      worst_z = std::max(worst_z, std::abs(p.value - true_cut.at(p.name.substr(4))) / p.sigma);
  state.counters["worst_value_z"] = worst_z;
  state.counters["true_traces"] = photo.true_traces;
}
BENCHMARK(BM_CutModel_Synthetic)
    ->ArgsProduct({{0, 1}, {1, 2, 3}})
    ->ArgNames({"brilliant", "seed"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The tier model (--model tiers) on the same stones as BM_CutModel_Synthetic, from a CAD
// without cut parameters. A chaton's cut change is a tier change exactly; a brilliant's is
// not (its star and lower-half lengths turn the upper and lower girdle facets about the
// axis too, which a tier's slope change does not express).
void BM_TierModel_Synthetic(benchmark::State& state) {
  const bool brilliant = state.range(0) == 1;
  const unsigned seed = static_cast<unsigned>(state.range(1));
  forward::Stone cad =
      brilliant ? inverse::testing::brilliant_8mm() : inverse::testing::chaton_8mm();
  const forward::Stone truth =
      forward::make_cut(cad.cut->type,
                        brilliant ? inverse::testing::brilliant_off_cad_cut()
                                  : inverse::testing::chaton_off_cad_cut(),
                        cad.material);
  cad.cut.reset();
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, 0.4, 50.0 * seed, Eigen::Vector3d(0.04, 0.02, 0.0));
  const auto photo = inverse::testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, seed);
  ReconstructOptions options;
  options.model = inverse::StoneModel::kTiers;
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(cad, {photo.observation}, options);
  set_fit_counters(state, fit,
                   inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose));
  state.counters["true_traces"] = photo.true_traces;
}
BENCHMARK(BM_TierModel_Synthetic)
    ->ArgsProduct({{0, 1}, {1, 2, 3}})
    ->ArgNames({"brilliant", "seed"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// A brilliant off its CAD as a whole (the cut values of BM_CutModel_Synthetic) and facet by
// facet (each facet of that cut turned by up to 0.1 or 0.2 deg, distances moved by up to
// 10 um), fitted with free facets from the CAD and with cut+facets.
void BM_CutThenFacets_Synthetic(benchmark::State& state) {
  const bool staged = state.range(0) == 1;
  const double facet_deg = 0.01 * static_cast<double>(state.range(1));
  const unsigned seed = static_cast<unsigned>(state.range(2));
  const forward::Stone cad = inverse::testing::brilliant_8mm();
  const forward::Stone design =
      forward::make_cut("round_brilliant", inverse::testing::brilliant_off_cad_cut(), cad.material);
  const forward::Stone truth = inverse::testing::perturbed(design, facet_deg, 0.01, seed);
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, 0.4, 50.0 * seed, Eigen::Vector3d(0.04, 0.02, 0.0));
  const auto photo = inverse::testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, seed);
  ReconstructOptions options;
  options.model = staged ? inverse::StoneModel::kCutThenFacets : inverse::StoneModel::kFacets;
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(cad, {photo.observation}, options);
  set_brilliant_counters(state, fit,
                         inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose));
  state.counters["true_traces"] = photo.true_traces;
}
BENCHMARK(BM_CutThenFacets_Synthetic)
    ->ArgsProduct({{0, 1}, {10, 20}, {1, 2, 3}})
    ->ArgNames({"cut_first", "facet_centideg", "seed"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// A photo taken with the laser tilted by tilt_centideg/100 deg (about an axis across the
// beam at azimuth 50 deg x seed), the rig still saying it is along -z: the chaton of
// BM_ChatonFit_Synthetic with free facets, and the brilliant true to its off-CAD cut with
// the cut model (BM_CutModel_Synthetic's stones), fitted with the laser as the rig says
// (laser_fitted 0) and with its tilt fitted under a 1 deg prior (1). tilt_error_deg: the
// largest |fitted - true| over the two tilt angles; tilt_z: that over the tilt's sigma.
void BM_LaserTilt_Synthetic(benchmark::State& state) {
  const bool brilliant = state.range(0) == 1;
  const double tilt_deg = 0.01 * static_cast<double>(state.range(1));
  const bool laser_fitted = state.range(2) == 1;
  const unsigned seed = static_cast<unsigned>(state.range(3));
  const forward::Stone cad =
      brilliant ? inverse::testing::brilliant_8mm() : inverse::testing::chaton_8mm();
  const forward::Stone truth =
      brilliant ? forward::make_cut("round_brilliant", inverse::testing::brilliant_off_cad_cut(),
                                    cad.material)
                : inverse::testing::perturbed(cad, 0.5, 0.02, 10 + seed);
  const rig::Rig rig = inverse::testing::lab_rig();
  const forward::StonePose pose =
      inverse::testing::tilted_pose(rig, 0.4, 70.0 * seed, Eigen::Vector3d(0.04, -0.03, 0.0));
  const double azimuth_rad = 50.0 * seed * M_PI / 180.0;
  const std::array<double, 2> tilt = {tilt_deg * M_PI / 180.0 * std::cos(azimuth_rad),
                                      tilt_deg * M_PI / 180.0 * std::sin(azimuth_rad)};
  auto photo = inverse::testing::synthetic_photo(
      truth, pose, inverse::rig_with_laser_tilt(rig, tilt), 0.1, 0.3, 0.3, seed);
  photo.observation.rig = rig;
  ReconstructOptions options;
  if (brilliant) options.model = inverse::StoneModel::kCut;
  if (laser_fitted) options.prior.laser_tilt_deg = 1.0;
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(cad, {photo.observation}, options);
  set_fit_counters(state, fit,
                   inverse::compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose));
  double tilt_error_deg = 0.0, tilt_z = 0.0;
  const char* axes[2] = {"x", "y"};
  for (const inverse::FittedParameter& p : fit.parameters)
    for (int k = 0; k < 2; ++k)
      if (p.name == std::string("photo_1.laser_tilt_") + axes[k] + "_deg") {
        const double error_deg = std::abs(p.value - tilt[k] * 180.0 / M_PI);
        tilt_error_deg = std::max(tilt_error_deg, error_deg);
        tilt_z = std::max(tilt_z, error_deg / p.sigma);
      }
  state.counters["tilt_error_deg"] = tilt_error_deg;
  state.counters["tilt_z"] = tilt_z;
  state.counters["fit_s"] = fit.time_s;
}
BENCHMARK(BM_LaserTilt_Synthetic)
    ->ArgsProduct({{0, 1}, {0, 30}, {0, 1}, {1, 2, 3}})
    ->ArgNames({"brilliant", "tilt_centideg", "laser_fitted", "seed"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The cut model where it does not apply: the demo photo's chaton has its facets off one by
// one (up to 0.5 deg), which no set of cut values reproduces.
void BM_CutModel_DemoPhoto(benchmark::State& state) {
  ReconstructOptions options;
  options.model = inverse::StoneModel::kCut;
  ReconstructResult fit;
  for (auto _ : state) fit = inverse::reconstruct(demo().cad, {demo_detections()}, options);
  set_fit_counters(state, fit, demo_difference(fit));
}
BENCHMARK(BM_CutModel_DemoPhoto)->Unit(benchmark::kMillisecond)->Iterations(1);

// The demo fit facet by facet: the normals the photo pins down, and the distances it
// barely sees (rig frame, against the truth), with the fit's own standard deviations.
void print_demo_facets(const ReconstructResult& fit) {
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
void print_detector_errors() {
  const DemoData& d = demo();
  inverse::PredictionOptions prediction;
  prediction.limits = ReconstructOptions{}.trace_limits;
  prediction.min_flux_rel = ReconstructOptions{}.min_predicted_flux_rel;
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

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (last_demo_fit()) {
    print_demo_facets(*last_demo_fit());
    print_detector_errors();
  }
  return 0;
}
