// The laser's beam profile carried through the stone to every exit beam.

#include "render/beam_profile.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/tracer.h"
#include "render/photo_renderer.h"
#include "rig/rig_json.h"

namespace facetlab::render {
namespace {

struct Traced {
  rig::Rig rig;
  forward::Stone stone;
  forward::Scene scene;
  forward::TraceResult result;
};

Traced chaton_on_lab_plane() {
  Traced t;
  t.rig = rig::read_rig_file(std::string(FACETLAB_SOURCE_DIR) + "/testdata/rigs/lab_plane.json");
  forward::Material glass;
  glass.refractive_index.constant = 1.55;
  // 12 mm across the girdle: the whole beam meets the stone (nothing missed).
  t.stone = forward::make_cut("chaton", {{"girdle_diameter_mm", 12.0}}, glass);
  t.scene = rig::scene_for_rig(t.rig);
  forward::TraceOptions options;
  options.record_tree = true;
  t.result = forward::trace_scene(t.stone, t.scene, options);
  return t;
}

TEST(BeamProfile, EveryExitBeamMapsBackInsideTheFootprint) {
  // Each exit beam's screen polygon is the image of part of the input footprint: carried
  // back, every vertex lies within the footprint's circumradius (the tracer's 64-gon of the
  // disc's area: r sqrt(2 pi / (64 sin(2 pi / 64))) = 1.0008 r).
  const Traced t = chaton_on_lab_plane();
  BeamProfile gaussian;
  gaussian.kind = BeamProfileKind::kGaussian;
  const auto profiles = exit_beam_profiles(t.stone, t.scene, t.result, gaussian);
  const double radius = t.scene.beams[0].radius_mm;
  int checked = 0;
  for (size_t k = 0; k < t.result.exit_beams.size(); ++k) {
    const auto& beam = t.result.exit_beams[k];
    if (!beam.screen) continue;
    ASSERT_FALSE(profiles[k].flat);
    for (const Eigen::Vector3d& p : beam.screen->polygon_in_rig) {
      const double r = (profiles[k].linear * p + profiles[k].offset).norm();
      EXPECT_LT(r, 1.0009 * radius + 1e-6) << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// Mean of the profile's exp(-2 r^2 / w^2) over the convex polygon `points` (offsets from
// the input beam's centre, across it), by brute force on a 300 x 300 midpoint grid.
double mean_profile(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& across_u,
                    const Eigen::Vector3d& across_v, double inverse_w2) {
  std::vector<Eigen::Vector2d> polygon;
  Eigen::AlignedBox2d box;
  for (const auto& p : points) {
    polygon.emplace_back(p.dot(across_u), p.dot(across_v));
    box.extend(polygon.back());
  }
  double sum = 0;
  int inside = 0;
  constexpr int kSteps = 300;
  for (int i = 0; i < kSteps; ++i) {
    for (int j = 0; j < kSteps; ++j) {
      const Eigen::Vector2d q = box.min() + box.sizes().cwiseProduct(Eigen::Vector2d(
                                                (i + 0.5) / kSteps, (j + 0.5) / kSteps));
      bool positive = false, negative = false;
      for (size_t k = 0; k < polygon.size(); ++k) {
        const Eigen::Vector2d a = polygon[k], b = polygon[(k + 1) % polygon.size()];
        const double cross = (b - a).x() * (q - a).y() - (b - a).y() * (q - a).x();
        positive = positive || cross > 0;
        negative = negative || cross < 0;
      }
      if (positive && negative) continue;
      ++inside;
      sum += std::exp(-2.0 * q.squaredNorm() * inverse_w2);
    }
  }
  return inside > 0 ? sum / inside : 0.0;
}

TEST(BeamProfile, EachTracesFluxIsTheProfileOverWhereItCameFrom) {
  // A trace's flux under the Gaussian = its flat-top flux x the profile's mean over the part
  // of the footprint it came from (its screen polygon carried back: an affine map, so the
  // polygon of the carried vertices) x footprint area / the profile's integral there
  // (2 R^2 / w^2 / (1 - exp(-2 R^2 / w^2)) for the disc). Brute force here; the renderer
  // weights its cells instead. And the profile moves flux toward the centre's traces.
  const Traced t = chaton_on_lab_plane();
  RenderOptions options;
  const RenderedLight flat = render_light(t.rig, t.result, options);
  BeamProfile gaussian;
  gaussian.kind = BeamProfileKind::kGaussian;
  gaussian.radius_1e2_mm = 0.8 * t.scene.beams[0].radius_mm;
  options.beam_profiles = exit_beam_profiles(t.stone, t.scene, t.result, gaussian);
  const RenderedLight shaped = render_light(t.rig, t.result, options);
  const Eigen::Vector3d d = t.scene.beams[0].direction_in_rig.normalized();
  const Eigen::Vector3d across_u = d.unitOrthogonal(), across_v = d.cross(across_u);
  const double w = gaussian.radius_1e2_mm, r = t.scene.beams[0].radius_mm;
  const double x = 2 * r * r / (w * w);
  int checked = 0;
  double largest_change = 0;
  for (size_t k = 0; k < flat.traces.size(); ++k) {
    const auto& beam = t.result.exit_beams[k];
    const RenderedTrace& f = flat.traces[k];
    if (!beam.screen || !(f.flux_w > 1e-6 * t.result.energy.input_w) ||
        f.outside_w > 1e-9 * f.flux_w || f.hole_w > 0) {
      continue;
    }
    std::vector<Eigen::Vector3d> carried;
    for (const auto& p : beam.screen->polygon_in_rig) {
      carried.push_back(options.beam_profiles[k].linear * p + options.beam_profiles[k].offset);
    }
    const double expected =
        f.flux_w * mean_profile(carried, across_u, across_v, 1 / (w * w)) * x / (1 - std::exp(-x));
    EXPECT_NEAR(shaped.traces[k].flux_w / expected, 1.0, 0.01) << k;
    largest_change = std::max(largest_change, std::abs(shaped.traces[k].flux_w / f.flux_w - 1));
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(largest_change, 0.2);
}

}  // namespace
}  // namespace facetlab::render
