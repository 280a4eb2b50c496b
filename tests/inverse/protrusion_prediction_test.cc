// Predicted traces of a stone with rounded edges carry their protrusions' image directions
// (thesis ch. 8.3), and the fit's residuals list them for every matched trace.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fit_fixtures.h"
#include "forward/tracer.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"
#include "rig/rig.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;
using PathKey = std::pair<std::vector<int>, std::string>;

// Edge rays sampled this finely: the first chord's turn is the edge's turn / 512.
constexpr int kSamples = 512;
// The chord's direction is projected over this step on the screen (mm).
constexpr double kChordStepMm = 0.01;

forward::Stone rounded(forward::Stone stone, double radius_mm) {
  stone.edges = forward::EdgeRounding{radius_mm, {}};
  return stone;
}

// The angle between two image directions (rad), in [0, pi].
double angle_between_rad(double a, double b) {
  return std::abs(std::remainder(a - b, 2.0 * kPi));
}

// Independently of the analytic model: each edge ray traced through the stone's facets
// (the sampled model), the curve's first chord on the screen, carried to the trace's centre
// on the screen (a screen direction looks different in the image elsewhere: perspective)
// and projected through the camera. Per beam path, the chords' image angles (rad).
std::map<PathKey, std::vector<double>> sampled_chord_angles_rad(const forward::Stone& stone,
                                                                const forward::StonePose& pose,
                                                                const rig::Rig& rig) {
  forward::Scene scene = rig::scene_for_rig(rig);
  scene.stone_pose = pose;
  scene.limits = PredictionOptions{}.limits;
  scene.model.edges = forward::EdgeModel::kSampled;
  scene.model.edge_samples = kSamples;
  std::map<PathKey, std::vector<double>> angles;
  std::map<PathKey, int> seen;
  for (const forward::ExitBeam& beam : forward::trace_scene(stone, scene).exit_beams) {
    const PathKey key{beam.path, beam.events};
    if (++seen[key] > 1 || !beam.screen) continue;
    const Eigen::Vector3d& centre = beam.screen->centroid_in_rig;
    const auto at = rig::pixel_from_screen_point(rig, centre);
    for (const forward::Protrusion& p : beam.protrusions) {
      if (!at || p.curve.size() < 2 || !p.curve[0].screen_in_rig || !p.curve[1].screen_in_rig)
        continue;
      const Eigen::Vector3d chord = *p.curve[1].screen_in_rig - *p.curve[0].screen_in_rig;
      if (!(chord.norm() > 0)) continue;
      const auto ahead =
          rig::pixel_from_screen_point(rig, centre + kChordStepMm * chord.normalized());
      if (!ahead) continue;
      angles[key].push_back(std::atan2(ahead->y() - at->y(), ahead->x() - at->x()));
    }
  }
  for (const auto& [key, count] : seen)
    if (count > 1) angles.erase(key);  // a path two beams share cannot be told apart
  return angles;
}

// For each angle of `from`, the distance to the nearest of `to` (rad).
std::vector<double> nearest_errors_rad(const std::vector<double>& from,
                                       const std::vector<double>& to) {
  std::vector<double> errors;
  for (double a : from) {
    double best = kPi;
    for (double b : to) best = std::min(best, angle_between_rad(a, b));
    errors.push_back(best);
  }
  return errors;
}

// The chaton of 0.03 mm edge radius on the lab rig: every visible trace has protrusions,
// and their directions are the sampled edge rays' on the screen. The sampled chord spans
// 1/512 of the edge's turn; between it and the analytic tangent (linearised Snell law along
// the path's planes) the forward models differ by up to 0.7 deg on this stone (0.6 deg at
// 1/4096: the difference is the models', not the chord's), well below the 2-3 deg to which
// a detector measures a protrusion's direction; 1 deg is asserted.
TEST(ProtrusionPrediction, PredictedAnglesAreTheSampledEdgeRaysInTheImage) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = rounded(chaton_8mm(), 0.03);
  const std::vector<PredictedBeam> beams =
      predict_traces(stone, rig.stone_pose, rig, PredictionOptions{});
  const auto sampled = sampled_chord_angles_rad(stone, rig.stone_pose, rig);
  ASSERT_GT(beams.size(), 20u);
  int with = 0, compared = 0;
  double worst_deg = 0;
  for (const PredictedBeam& b : beams) {
    with += b.protrusion_angles_rad.empty() ? 0 : 1;
    const auto found = sampled.find({b.path, b.events});
    if (found == sampled.end()) continue;
    // The analytic model follows the path's planes; a sampled edge ray of a deep beam may
    // leave the path's facets at once, and its protrusion then has no chord.
    EXPECT_GE(b.protrusion_angles_rad.size(), found->second.size());
    for (double e : nearest_errors_rad(found->second, b.protrusion_angles_rad)) {
      worst_deg = std::max(worst_deg, e * kDegPerRad);
      ++compared;
    }
  }
  // Thesis ch. 8.3: every trace of a rounded-edge stone shows protrusions.
  EXPECT_EQ(with, static_cast<int>(beams.size()));
  EXPECT_GT(compared, 2 * static_cast<int>(beams.size()));
  EXPECT_LT(worst_deg, 1.0);
}

// Without rounding, or told not to, nothing changes but the missing angles.
TEST(ProtrusionPrediction, OffWithoutRoundingOrWhenTurnedOff) {
  const rig::Rig rig = lab_rig();
  const forward::Stone sharp = chaton_8mm();
  PredictionOptions off;
  off.protrusions = false;
  const std::vector<PredictedBeam> plain = predict_traces(sharp, rig.stone_pose, rig, {});
  const std::vector<PredictedBeam> rounded_off =
      predict_traces(rounded(sharp, 0.03), rig.stone_pose, rig, off);
  const std::vector<PredictedBeam> rounded_on =
      predict_traces(rounded(sharp, 0.03), rig.stone_pose, rig, {});
  ASSERT_EQ(plain.size(), rounded_off.size());
  ASSERT_EQ(plain.size(), rounded_on.size());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_TRUE(plain[i].protrusion_angles_rad.empty());
    EXPECT_TRUE(rounded_off[i].protrusion_angles_rad.empty());
    // Rounding draws protrusions; it does not move a trace (the beams are the same).
    EXPECT_EQ(plain[i].pixel, rounded_on[i].pixel);
    EXPECT_EQ(plain[i].flux_w, rounded_on[i].flux_w);
  }
}

// The fit of a rounded chaton tilted on its seat: every matched trace lists its predicted
// protrusion angles, those of the true stone's sampled edge rays within 1 deg (as above; the
// fitted stone and seat are within hundredths of a degree of the truth). The stone is the
// CAD's: facets moved apart split its vertices into short edges, and a beam then has other
// bounding edges than the fitted stone's (a few beams that graze a vertex still do; at most
// 2 % of the matched traces are allowed to).
TEST(ProtrusionPredictionReleaseOnly, FitListsPredictedAnglesForEveryMatchedTrace) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = rounded(chaton_8mm(), 0.03);
  const forward::Stone& truth = cad;
  const forward::StonePose pose =
      testing::tilted_pose(rig, 0.3, 40.0, Eigen::Vector3d(0.03, -0.02, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.0, 0.0, 4);
  ReconstructOptions options;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  ASSERT_GT(fit.matched, 20);
  const auto sampled = sampled_chord_angles_rad(truth, pose, rig);
  std::map<std::string, PathKey> by_names;
  for (const auto& [key, angles] : sampled)
    by_names[path_names(cad, key.first) + "|" + key.second] = key;
  int compared = 0, other_edges = 0;
  for (const TraceResidual& r : fit.residuals) {
    EXPECT_FALSE(r.protrusions_predicted_deg.empty()) << r.path;
    const auto key = by_names.find(r.path + "|" + r.events);
    if (key == by_names.end()) continue;
    std::vector<double> predicted_rad;
    for (double deg : r.protrusions_predicted_deg) predicted_rad.push_back(deg * kRadPerDeg);
    // A beam that grazes a vertex the fitted facets split differently has other edges.
    if (predicted_rad.size() < sampled.at(key->second).size()) {
      ++other_edges;
      continue;
    }
    for (double e : nearest_errors_rad(sampled.at(key->second), predicted_rad)) {
      EXPECT_LT(e * kDegPerRad, 1.0) << r.path;
      ++compared;
    }
  }
  EXPECT_GT(compared, 3 * fit.matched);
  EXPECT_LE(other_edges, fit.matched / 50);

  options.predict_protrusions = false;
  for (const TraceResidual& r : reconstruct(cad, {photo.observation}, options).residuals)
    EXPECT_TRUE(r.protrusions_predicted_deg.empty());
}

}  // namespace
}  // namespace facetlab::inverse
