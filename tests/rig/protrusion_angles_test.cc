// Protrusion directions in the image (thesis ch. 8.3): the angle from +u toward +v in which
// a protrusion leaves its trace, against the chord to its first finely sampled edge ray.
#include "rig/protrusion_angles.h"

#include <gtest/gtest.h>

#include <cmath>

#include "forward/cuts.h"
#include "forward/tracer.h"
#include "rig_fixtures.h"
#include "util/math.h"

namespace facetlab::rig {
namespace {

TEST(ProtrusionAngles, FollowTheSampledCurveInThePicture) {
  const Rig rig = testing::plane_rig();
  forward::Material glass;
  glass.refractive_index.constant = 1.55;
  forward::Stone stone = forward::make_cut("chaton", {{"girdle_diameter_mm", 8.0}}, glass);
  stone.edges = forward::EdgeRounding{0.03, {}};
  forward::Scene scene;
  forward::SceneBeam beam;
  beam.center_in_rig = Eigen::Vector3d(0.011, 0.007, 20.0);
  beam.radius_mm = 3.0;
  scene.beams.push_back(beam);
  scene.screen = rig.screen;
  scene.limits.max_depth = 8;
  scene.model.edges = forward::EdgeModel::kSampled;
  scene.model.edge_samples = 2000;
  const forward::TraceResult r = forward::trace_scene(stone, scene);
  int compared = 0, over_a_degree = 0;
  for (const forward::ExitBeam& b : r.exit_beams) {
    const std::vector<double> angles = protrusion_image_angles_rad(rig, b);
    Eigen::Vector2d at;
    if (!b.screen || !pixel_from_screen_point<double>(rig, b.screen->centroid_in_rig, &at)) {
      EXPECT_TRUE(angles.empty());
      continue;
    }
    size_t k = 0;
    for (const forward::Protrusion& p : b.protrusions) {
      if (!p.screen_tangent_in_rig) continue;
      ASSERT_LT(k, angles.size());
      const double angle = angles[k++];
      if (p.curve.size() < 2 || !p.curve[0].screen_in_rig || !p.curve[1].screen_in_rig) continue;
      // The curve starts where the edge's rays at turn 0 land (beside the centroid).
      Eigen::Vector2d start, next;
      if (!pixel_from_screen_point<double>(rig, *p.curve[0].screen_in_rig, &start) ||
          !pixel_from_screen_point<double>(rig, *p.curve[1].screen_in_rig, &next)) {
        continue;
      }
      const Eigen::Vector2d chord = next - start;
      if (chord.norm() < 1e-6) continue;  // below the image's rounding
      // The chord to the ray at turn / 2000 bends from the tangent by half the curve's
      // turning over that step: under a degree, except close to a critical angle, where the
      // curve turns without bound (a few degrees at most over this step).
      const double diff = std::remainder(std::atan2(chord.y(), chord.x()) - angle, 2 * kPi);
      EXPECT_LT(std::abs(diff), 3.0 * kRadPerDeg);
      if (std::abs(diff) > 1.0 * kRadPerDeg) ++over_a_degree;
      ++compared;
    }
    EXPECT_EQ(k, angles.size());
  }
  EXPECT_GT(compared, 200);
  EXPECT_LT(over_a_degree, compared / 50);
}

}  // namespace
}  // namespace facetlab::rig
