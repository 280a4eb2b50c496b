// Renderer speed: a 2000 x 2000 photo of a round brilliant on the shipped plane
// rig (testdata/rigs/lab_plane.json), tracing done once outside the timing loop. Counters:
// exit beams on the screen and rendered traces.
#include <benchmark/benchmark.h>

#include "forward/cuts.h"
#include "forward/tracer.h"
#include "render/photo_renderer.h"
#include "rig/rig.h"
#include "rig/rig_json.h"

namespace facetlab::render {

using rig::read_rig_file;
using rig::Rig;
using rig::scene_for_rig;
namespace {

struct Prepared {
  Rig rig;
  forward::TraceResult traces;
};

Prepared prepare() {
  Prepared p;
  p.rig = read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
  forward::Material glass;
  glass.refractive_index.constant = 1.55;
  forward::Scene scene = scene_for_rig(p.rig);
  scene.limits.min_flux_rel = 1e-6;
  p.traces = forward::trace_scene(forward::make_cut("round_brilliant", {}, glass), scene);
  return p;
}

void BM_RenderLight(benchmark::State& state) {
  const Prepared p = prepare();
  RenderOptions options;
  RenderedLight light;
  for (auto _ : state) {
    light = render_light(p.rig, p.traces, options);
    benchmark::DoNotOptimize(light.flux_w.data);
  }
  state.counters["exit_beams"] = static_cast<double>(p.traces.exit_beams.size());
}
BENCHMARK(BM_RenderLight)->Unit(benchmark::kMillisecond);

void BM_RenderPhotoWithNoise(benchmark::State& state) {
  const Prepared p = prepare();
  RenderOptions options;
  SensorSettings sensor;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const Photo photo = render_photo(p.rig, p.traces, options, sensor, seed++);
    benchmark::DoNotOptimize(photo.image.data);
  }
}
BENCHMARK(BM_RenderPhotoWithNoise)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facetlab::render

BENCHMARK_MAIN();
