// Tracer speed against the user's accuracy knobs: a chaton (17 facets) and a round
// brilliant (57) lit along the axis by a disc beam wider than the stone, for flux cut-offs
// 1e-2 ... 1e-8 (depth 40) and for depth limits 4 ... 32 (cut-off 1e-8). Counters: exit
// beams, beams created, and the untraced fraction of the input flux. The stone's solid is
// prepared once outside the timing loop; BM_PrepareStone times that step, for the designs
// (corners where many facets meet exactly) and for stones off their design (every corner
// where three facets meet: the stones a fit traces).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include "forward/cuts.h"
#include "forward/narrow_facets.h"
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

// Rounded edges (thesis ch. 8): the cost of each protrusion model over a plain trace, for a
// stone with 30 um edges under a plane screen, flux cut-off 1e-6, depth 12. The narrow-facet
// model builds (CGAL) and traces a stone with k = 8 facets per edge on every call.
Scene protrusion_scene(EdgeModel model) {
  Scene scene = axial_scene(1e-6, 12);
  scene.screen.kind = Screen::Kind::kPlane;
  scene.screen.point_in_rig = Eigen::Vector3d(0, 0, 100);
  scene.screen.normal_in_rig = -Eigen::Vector3d::UnitZ();
  scene.model.edges = model;
  return scene;
}

Stone rounded(const std::string& type) {
  Stone stone = bench_stone(type);
  stone.edges = EdgeRounding{0.03, {}};
  return stone;
}

void BM_TraceEdges(benchmark::State& state, const std::string& type, EdgeModel model) {
  const PreparedStone stone = prepare_stone(rounded(type));
  const Scene scene = protrusion_scene(model);
  TraceResult result;
  for (auto _ : state) {
    result = trace_scene(stone, scene);
    benchmark::DoNotOptimize(result.exit_beams.data());
  }
  double protrusions = 0;
  for (const ExitBeam& b : result.exit_beams)
    protrusions += static_cast<double>(b.protrusions.size());
  state.counters["exit_beams"] = static_cast<double>(result.exit_beams.size());
  state.counters["protrusions"] = protrusions;
}
BENCHMARK_CAPTURE(BM_TraceEdges, chaton_off, std::string("chaton"), EdgeModel::kOff)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, chaton_analytic, std::string("chaton"), EdgeModel::kAnalytic)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, chaton_sampled, std::string("chaton"), EdgeModel::kSampled)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, chaton_narrow_facets, std::string("chaton"),
                  EdgeModel::kNarrowFacets)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, brilliant_off, std::string("round_brilliant"), EdgeModel::kOff)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, brilliant_analytic, std::string("round_brilliant"),
                  EdgeModel::kAnalytic)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TraceEdges, brilliant_sampled, std::string("round_brilliant"),
                  EdgeModel::kSampled)
    ->Unit(benchmark::kMillisecond);

using EdgeKey = std::tuple<int, std::string, std::vector<int>, int, int>;
// The analytic tangent, or the chord from the trace to the first edge ray of the curve.
std::map<EdgeKey, Eigen::Vector3d> tangents(const TraceResult& r, bool chord) {
  std::map<EdgeKey, Eigen::Vector3d> out;
  for (const ExitBeam& b : r.exit_beams)
    for (const Protrusion& p : b.protrusions)
      if (p.curve.size() >= 2) {
        const Eigen::Vector3d& d0 = p.curve[0].direction_in_rig;
        const Eigen::Vector3d& d1 = p.curve[1].direction_in_rig;
        out[{b.input_beam, b.events, b.path, p.facet_a, p.facet_b}] =
            chord ? Eigen::Vector3d((d1 - d1.dot(d0) * d0).normalized()) : p.tangent_in_rig;
      }
  return out;
}

// Agreement with the analytic tangent: the median angle (deg) between it and the chord to
// the first edge ray of the sampled model (N turns) or the narrow-facet model (k facets),
// over the chaton's protrusions. Both fall as O(1/N), O(1/k): the first ray sits at
// turn / N and turn / (2k).
void BM_EdgeAgreement(benchmark::State& state, EdgeModel model) {
  const Stone stone = rounded("chaton");
  const auto analytic = tangents(trace_scene(stone, protrusion_scene(EdgeModel::kAnalytic)), false);
  Scene scene = protrusion_scene(model);
  scene.model.edge_samples = static_cast<int>(state.range(0));
  scene.model.narrow_facets = static_cast<int>(state.range(0));
  std::vector<double> errors_deg;
  for (auto _ : state) {
    const TraceResult r = trace_scene(stone, scene);
    errors_deg.clear();
    for (const auto& [key, t] : tangents(r, true)) {
      const auto found = analytic.find(key);
      if (found == analytic.end()) continue;
      errors_deg.push_back(std::atan2(t.cross(found->second).norm(), t.dot(found->second)) *
                           kDegPerRad);
    }
  }
  std::sort(errors_deg.begin(), errors_deg.end());
  state.counters["compared"] = static_cast<double>(errors_deg.size());
  state.counters["median_deg"] = errors_deg.empty() ? NAN : errors_deg[errors_deg.size() / 2];
}
BENCHMARK_CAPTURE(BM_EdgeAgreement, sampled, EdgeModel::kSampled)
    ->RangeMultiplier(4)
    ->Range(8, 512)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_EdgeAgreement, narrow_facets, EdgeModel::kNarrowFacets)
    ->RangeMultiplier(2)
    ->Range(2, 16)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facetlab::forward

BENCHMARK_MAIN();
