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
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/reconstruct_scoring.h"
#include "forward/cuts.h"
#include "forward/stone_file.h"
#include "inverse/laser_tilt.h"
#include "inverse/reconstruct.h"
#include "inverse/stone_comparison.h"
#include "rig/rig_json.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/error.h"
#include "util/math.h"

namespace {

using namespace facetlab;
using inverse::ReconstructOptions;
using inverse::ReconstructResult;

// The basin's success criterion: the chaton accuracy target (every facet within 0.02 deg).
constexpr double kSuccessDeg = 0.02;

using bench::demo;
using bench::demo_detections;
using bench::demo_difference;
using bench::demo_observation;
using bench::DemoData;
using bench::detect_demo_photo;
using bench::last_demo_fit;
using bench::set_brilliant_counters;
using bench::set_fit_counters;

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
  const double azimuth_rad = 50.0 * seed * kPi / 180.0;
  const std::array<double, 2> tilt = {tilt_deg * kPi / 180.0 * std::cos(azimuth_rad),
                                      tilt_deg * kPi / 180.0 * std::sin(azimuth_rad)};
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
        const double error_deg = std::abs(p.value - tilt[k] * 180.0 / kPi);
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

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (last_demo_fit()) {
    bench::print_demo_facets(*last_demo_fit());
    bench::print_detector_errors();
  }
  return 0;
}
