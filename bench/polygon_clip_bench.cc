// Cost of the beam tracer's geometric core: convex polygon clipping and the split of a beam
// among a stone's facets (forward/polygon2.h, forward/beam_split.h).

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "forward/beam_split.h"
#include "forward/polygon2.h"
#include "forward/stone_geometry.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

// n points at sorted random angles on a random rotated ellipse around the origin.
ConvexPolygon2 random_convex(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> angle(n);
  for (double& a : angle) a = 2 * kPi * unit(rng);
  std::sort(angle.begin(), angle.end());
  angle.erase(std::unique(angle.begin(), angle.end()), angle.end());
  const Eigen::Vector2d center(unit(rng) - 0.5, unit(rng) - 0.5);
  const double a = 0.3 + unit(rng), b = 0.3 + unit(rng);
  const Eigen::Rotation2Dd rotation(2 * kPi * unit(rng));
  std::vector<Eigen::Vector2d> v;
  for (double t : angle)
    v.push_back(center + rotation * Eigen::Vector2d(a * std::cos(t), b * std::sin(t)));
  return labelled_polygon(v);
}

// Polygon pairs with `n` vertices each (state.range(0)), intersected in turn.
void BM_IntersectConvexPairs(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const int n = static_cast<int>(state.range(0));
  std::vector<ConvexPolygon2> polygons;
  for (int k = 0; k < 256; ++k) polygons.push_back(random_convex(rng, n));
  size_t k = 0;
  for (auto _ : state) {
    const ConvexPolygon2 result = intersect(polygons[k % 256], polygons[(k + 1) % 256]);
    benchmark::DoNotOptimize(result.vertices.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IntersectConvexPairs)->Arg(4)->Arg(8)->Arg(16);

// A random convex stone of `count` facets (unit normals, distances 0.8..1.2 mm).
std::vector<Facet> random_stone(std::mt19937_64& rng, int count) {
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> distance(0.8, 1.2);
  for (;;) {
    std::vector<Facet> facets;
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector3d n(gauss(rng), gauss(rng), gauss(rng));
      facets.push_back({"f" + std::to_string(k), "side", n.normalized(), distance(rng)});
    }
    try {
      compute_geometry(facets, "bench");
      return facets;
    } catch (const InputError&) {
    }
  }
}

// A square beam covering the whole stone (all front facets give a piece), from outside.
void BM_SplitBeamCovering57FacetStone(benchmark::State& state) {
  std::mt19937_64 rng(57);
  const std::vector<Facet> facets = random_stone(rng, 57);
  const StoneFaces stone = make_stone_faces(facets, compute_geometry(facets, "bench"));
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();
  const Beam beam = make_beam(d, -5.0 * d, labelled_polygon({{-4, -4}, {4, -4}, {4, 4}, {-4, 4}}));
  size_t pieces = 0;
  for (auto _ : state) {
    const BeamSplit split = split_beam_from_outside(stone, beam);
    pieces = split.pieces.size();
    benchmark::DoNotOptimize(split.missed_area_mm2);
  }
  state.counters["pieces"] = static_cast<double>(pieces);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplitBeamCovering57FacetStone);

}  // namespace
}  // namespace facetlab::forward

BENCHMARK_MAIN();
