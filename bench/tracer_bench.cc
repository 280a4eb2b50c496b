// Tracer speed against the user's accuracy knobs: a chaton (17 facets) and a round
// brilliant (57) lit along the axis by a disc beam wider than the stone, for flux cut-offs
// 1e-2 ... 1e-8 (depth 40) and for depth limits 4 ... 32 (cut-off 1e-8). Counters: exit
// beams, beams created, and the untraced fraction of the input flux. The stone's solid is
// prepared once outside the timing loop; BM_PrepareStone times that step, for the designs
// (corners where many facets meet exactly) and for stones off their design (every corner
// where three facets meet: the stones a fit traces).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "forward/cuts.h"
#include "forward/tracer.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

Stone bench_stone(const std::string& type) {
  Material glass;
  glass.refractive_index.constant = 1.55;
  return make_cut(type, {}, glass);
}

Scene axial_scene(double min_flux_rel, int max_depth) {
  Scene scene;
  SceneBeam beam;
  beam.direction_in_rig = -Eigen::Vector3d::UnitZ();
  beam.radius_mm = 20.0;                                    // covers the whole stone
  beam.center_in_rig = Eigen::Vector3d(0.013, 0.007, 0.0);  // off the symmetry axis: no ties
  scene.beams.push_back(beam);
  scene.limits.min_flux_rel = min_flux_rel;
  scene.limits.max_depth = max_depth;
  return scene;
}

void run(benchmark::State& state, const std::string& type, double min_flux_rel, int max_depth) {
  const PreparedStone stone = prepare_stone(bench_stone(type));
  const Scene scene = axial_scene(min_flux_rel, max_depth);
  TraceResult result;
  for (auto _ : state) {
    result = trace_scene(stone, scene);
    benchmark::DoNotOptimize(result.exit_beams.data());
  }
  state.counters["exit_beams"] = static_cast<double>(result.exit_beams.size());
  state.counters["beams"] = static_cast<double>(result.beams_created);
  state.counters["untraced_rel"] = result.energy.untraced_w / result.energy.input_w;
}

void BM_TraceFluxCutoff(benchmark::State& state, const std::string& type) {
  run(state, type, std::pow(10.0, -static_cast<double>(state.range(0))), 40);
}
void BM_TraceDepth(benchmark::State& state, const std::string& type) {
  run(state, type, 1e-8, static_cast<int>(state.range(0)));
}

// The exact solid (CGAL, rational arithmetic) that trace_scene(Stone) computes first.
void BM_PrepareStone(benchmark::State& state, const std::string& type) {
  const Stone stone = bench_stone(type);
  for (auto _ : state) benchmark::DoNotOptimize(prepare_stone(stone).faces.faces.data());
}
// Every normal turned by up to 0.5 deg, every distance moved by up to 20 um.
void BM_PrepareStone_OffDesign(benchmark::State& state, const std::string& type) {
  Stone stone = bench_stone(type);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (Facet& f : stone.facets) {
    const Eigen::Vector3d axis =
        Eigen::AngleAxisd(kPi * unit(rng), f.normal_in_stone) * f.normal_in_stone.unitOrthogonal();
    f.normal_in_stone = Eigen::AngleAxisd(0.5 * kPi / 180.0 * unit(rng), axis) * f.normal_in_stone;
    f.distance_mm += 0.02 * unit(rng);
  }
  for (auto _ : state) benchmark::DoNotOptimize(prepare_stone(stone).faces.faces.data());
}
BENCHMARK_CAPTURE(BM_PrepareStone, chaton, std::string("chaton"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PrepareStone, round_brilliant, std::string("round_brilliant"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PrepareStone_OffDesign, chaton, std::string("chaton"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PrepareStone_OffDesign, round_brilliant, std::string("round_brilliant"))
    ->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_TraceFluxCutoff, chaton, std::string("chaton"))
    ->DenseRange(2, 8, 2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceFluxCutoff, round_brilliant, std::string("round_brilliant"))
    ->DenseRange(2, 8, 2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceDepth, chaton, std::string("chaton"))
    ->RangeMultiplier(2)
    ->Range(4, 32)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceDepth, round_brilliant, std::string("round_brilliant"))
    ->RangeMultiplier(2)
    ->Range(4, 32)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facetlab::forward

BENCHMARK_MAIN();
