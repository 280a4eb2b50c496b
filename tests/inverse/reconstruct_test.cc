#include "inverse/reconstruct.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "inverse/stone_comparison.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;
using testing::perturbed;
using testing::tilted_pose;

// Whether the fit held the facet's normal at the CAD (the photos do not determine it).
bool normal_held(const ReconstructResult& fit, const std::string& facet) {
  for (const FittedParameter& p : fit.parameters)
    if (!p.determined && p.name == facet + ".slope_dev_deg") return true;
  return false;
}

// The facets whose normal the fit held at the CAD, in the CAD's order.
std::vector<std::string> held_normals(const ReconstructResult& fit) {
  std::vector<std::string> held;
  for (const FacetDeviation& d : fit.deviations)
    if (normal_held(fit, d.name)) held.push_back(d.name);
  return held;
}

// What the photos of a brilliant leave undetermined (docs/reconstruction.md, "The round
// brilliant"): only upper girdle facets, whose few deep sliver beams are off by more than
// 1 px even at the true normal, and of those 1-2 of 16 from one photo (none or one from two
// photos of the turned stone, 0-1 from three or four). A fit that held more, or any other
// kind of facet, would pass an "held or accurate" check per facet without fitting anything.
void expect_few_upper_girdle_normals_held(const ReconstructResult& fit, std::size_t max_held) {
  const std::vector<std::string> held = held_normals(fit);
  EXPECT_LE(held.size(), max_held) << held.size() << " normals held";
  for (const std::string& name : held)
    EXPECT_EQ(name.rfind("upper_girdle_", 0), 0u) << name << " held";
}

// The chaton target (every facet within 0.02 deg): facets off by up to 0.5 deg and 20 um, the stone
// tilted 0.5 deg and 50 um off-centre on its seat, 30 % of the traces missing and 30 % spurious
// ones: every facet normal recovered within 0.02 deg, in the rig frame (the frame the photo
// measures; inverse/gauge.h). Release only: 40 s under the sanitizers, where
// ReconstructCli.ChatonFromTheRenderedDemoPhoto runs the same fit from a photo.
TEST(ReconstructReleaseOnly, ChatonFacetsFromOnePhotoWithMissingAndSpuriousTraces) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.5, 0.02, 11);
  const forward::StonePose pose = tilted_pose(rig, 0.5, 70.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 5);
  ReconstructOptions options;
  std::vector<std::string> progress;
  options.progress = [&progress](const std::string& line) { progress.push_back(line); };
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  // No pass repeats the one before it (the same round and gate, the same matches: its fit
  // would start where the last one ended); its line would repeat the counts and the rms.
  std::string last_pass;
  for (const std::string& line : progress) {
    if (line.rfind("round ", 0) != 0) continue;
    const std::size_t gate = line.find(" gate "), flux = line.find(", flux weight"),
                      matched = line.find(", matched "), fit_end = line.find(" before the fit");
    ASSERT_TRUE(gate != std::string::npos && flux != std::string::npos &&
                matched != std::string::npos && fit_end != std::string::npos)
        << line;
    const std::string pass = line.substr(0, line.find('.')) + line.substr(gate, flux - gate) +
                             line.substr(matched, fit_end - matched);
    EXPECT_NE(pass, last_pass) << line;
    last_pass = pass;
  }
  // Most true traces are found again; a few stay unmatched where a spurious spot or a
  // neighbour sits closer than the final gate allows to decide.
  EXPECT_GT(fit.matched, 0.6 * photo.true_traces);
  // 0.1 px noise per axis is 0.14 px in the plane; the rest is the few spurious spots
  // within the final 3 px gate.
  EXPECT_LT(fit.rms_px, 0.5);
  EXPECT_GT(fit.rms_cad_px, 10.0);  // the CAD start was far off
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
  // Distances come from the traces' centroids (inverse/distance_slopes.h); each is as far
  // from the truth as its own sigma says (3.5 sigma: one of the 17 exceeds it by chance
  // with p < 1 %).
  const StoneDifference difference = compare_in_rig(fit.fitted, fit.fitted_pose[0], truth, pose);
  for (const FacetDifference& f : difference.facets) {
    const auto deviation = std::find_if(fit.deviations.begin(), fit.deviations.end(),
                                        [&](const FacetDeviation& d) { return d.name == f.name; });
    ASSERT_NE(deviation, fit.deviations.end());
    EXPECT_LT(std::abs(f.distance_mm), 3.5 * deviation->distance_sigma_mm) << f.name;
  }
  // Each facet's trace count, counted again from the residuals' paths (names).
  for (const FacetDeviation& d : fit.deviations) {
    int traces = 0;
    for (const TraceResidual& r : fit.residuals)
      traces += (" " + r.path + " ").find(" " + d.name + " ") != std::string::npos;
    EXPECT_EQ(d.matched_traces, traces) << d.name;
    EXPECT_GE(d.matched_traces, kFewTraces) << d.name;  // a chaton's facets are all well seen
  }
}

// A parameter the photo does not determine well enough is held at the CAD and keeps the
// CAD's uncertainty (its prior sigma), not the sigma the fit would give it around the rest
// of the stone. With determined_ratio 0.2 the crown distances (sigma ~20 um against a 50 um
// prior) count as not determined.
TEST(ReconstructReleaseOnly, HeldParametersKeepTheirPriorSigma) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.3, 0.02, 13);
  const forward::StonePose pose = tilted_pose(rig, 0.3, 10.0, Eigen::Vector3d(0.02, 0.01, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 6);
  ReconstructOptions options;
  options.determined_ratio = 0.2;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  int held = 0;
  for (const FittedParameter& p : fit.parameters) {
    if (p.determined || p.name.find("photo_") == 0) continue;
    EXPECT_EQ(p.sigma, p.prior_sigma) << p.name;
    ++held;
  }
  EXPECT_GT(held, 0);
}

// The same with the first passes tied by symmetry (one slope per tier of facets): the
// coarse model hands over to the free facets and the target is still met.
TEST(ReconstructReleaseOnly, ChatonWithTierTiedFirstPasses) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.5, 0.02, 12);
  const forward::StonePose pose = tilted_pose(rig, 0.4, 200.0, Eigen::Vector3d(-0.04, 0.02, 0.01));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 9);
  ReconstructOptions options;
  options.coarse_passes = 2;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
}

// Two photos of the same stone, turned 22.5 deg on its seat between them, fitted jointly:
// one set of facets, one seat pose per photo; both poses and all facets come back.
TEST(ReconstructReleaseOnly, TwoPhotosOfATurnedStoneFittedJointly) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.5, 0.02, 13);
  std::vector<PhotoObservation> photos;
  std::vector<forward::StonePose> poses;
  for (int p = 0; p < 2; ++p) {
    const double turn_deg = 22.5 * p;
    forward::StonePose pose =
        tilted_pose(rig, 0.3 + 0.2 * p, 60.0 + 90.0 * p, Eigen::Vector3d(0.03 * p, -0.02, 0.0));
    pose.rig_from_stone_rotation =
        pose.rig_from_stone_rotation *
        Eigen::AngleAxisd(turn_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    testing::SyntheticPhoto photo =
        testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 20 + p);
    photo.observation.turn_deg = turn_deg;
    photos.push_back(photo.observation);
    poses.push_back(pose);
  }
  const ReconstructResult fit = reconstruct(cad, photos, {});
  ASSERT_EQ(fit.fitted_pose.size(), 2u);
  for (int p = 0; p < 2; ++p) {
    double worst = 0;
    for (std::size_t i = 0; i < truth.facets.size(); ++i) {
      const Eigen::Vector3d fitted =
          fit.fitted_pose[p].rig_from_stone_rotation * fit.fitted.facets[i].normal_in_stone;
      const Eigen::Vector3d real =
          poses[p].rig_from_stone_rotation * truth.facets[i].normal_in_stone;
      worst = std::max(worst, testing::angle_deg(fitted, real));
    }
    EXPECT_LT(worst, 0.02) << "photo " << p + 1;
  }
}

// A round brilliant whose facets are exactly the CAD's, on its nominal seat: the fit must
// stay there. It did not (0.17-0.52 deg) while every round refitted the distances (which
// trace positions barely fix, so they wandered by tens of um and opened and closed sliver
// beams) and while only the round's own beams took part in the matching (a shallow beam
// whose detection was missing took a deep beam's).
TEST(ReconstructReleaseOnly, BrilliantStartedAtTheTruthStaysThere) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::brilliant_8mm();
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(cad, rig.stone_pose, rig, 0.1, 0.3, 0.3, 1);
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, ReconstructOptions{});
  EXPECT_GT(fit.matched, 0.6 * photo.true_traces);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, cad, rig.stone_pose), 0.02);
}

// A brilliant whose facets are off by up to 0.4 deg and 20 um, tilted 0.5 deg and 58 um
// off-centre on its seat (BM_Brilliant_Synthetic's 0.4 deg, seed 2): the brilliant target's 0.05
// deg on every facet. The first round locks lower girdle facets 4 and 11 onto each other's traces
// (0.61 and 0.71 deg off, 7 and 8 matched of ~88 predicted beams); the search of the
// locked facets against each other's detections frees them, and the search after the
// distance round finds upper girdle facets 7 and 11 (0 of their beams landing before).
// Before both: 0.71 deg. The basin (how often a larger perturbation still converges) is
// measured by BM_Brilliant_* in bench/reconstruct_bench.cc (docs/reconstruction.md).
TEST(ReconstructReleaseOnly, BrilliantFacetsOffByFourTenthsOfADegree) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::brilliant_8mm();
  const forward::Stone truth = perturbed(cad, 0.4, 0.02, 12);
  const forward::StonePose pose = tilted_pose(rig, 0.5, 80.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 2);
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, ReconstructOptions{});
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.05);
  // A normal the fit calls determined is met by a trace of the final match: one that no
  // trace confirms is held at the CAD instead.
  for (const FacetDeviation& d : fit.deviations)
    EXPECT_TRUE(normal_held(fit, d.name) || d.matched_traces > 0) << d.name;
  // One photo: at most the 1-2 upper girdle facets it leaves undetermined are held.
  expect_few_upper_girdle_normals_held(fit, 2);
}

// The brilliant target (every facet within 0.05 deg) from more photos than one
// (docs/reconstruction.md, "The round brilliant"): three photos of the stone turned by 22.5 deg
// each, facets off by up to 0.5 deg, put every facet within 0.05 deg and hold none. The hard seed:
// upper girdle facet 9 is seen by three detected traces, and with one distance round the fit left
// them 0.34-0.84 px off and the facet 0.053 deg; the second round (re-simulated, fresh distance
// slopes) brings it to 0.009 deg.
TEST(ReconstructReleaseOnly, BrilliantFromThreeTurnedPhotosEveryFacet) {
  const testing::BrilliantCase c = testing::brilliant_case(0.5, 1, 3);
  const ReconstructResult fit = reconstruct(c.cad, c.photos, ReconstructOptions{});
  EXPECT_LT(compare_in_rig(fit.fitted, fit.fitted_pose[0], c.truth, c.pose).worst_normal_deg, 0.05);
  for (const FittedParameter& p : fit.parameters)
    EXPECT_TRUE(p.determined || p.name.find(".slope_dev_deg") == std::string::npos) << p.name;
}

// A fit that ends converged leaves the detector's noise: 0.1 px per axis in the synthetic
// photos, so 0.14 px rms for the right model and matches, and what the centroids' linear
// distance slopes miss on top. Three photos at 0.5 deg, seed 3, every match of the final
// round right: with one distance round its fit stopped before it converged, at 0.37 px
// rms with 1604 traces matched of 2111 (the second round re-linearises the slivers'
// centroids about the distances the first reached).
// Four photos at 0.5 deg, seed 1: upper girdle facet 9's true path (through pavilion 1 and
// lower girdle 9) is predicted 2.0-2.3x brighter than its detections, a sliver whose flux
// the distances move by 0.3 decade per 10 um. Judged as strictly as the bulk (0.1 decade
// at the fit's flux weight of 16) it was never matched, and the facet ended 0.27 deg off,
// called determined; with each beam's own flux sigma it ends within 0.01 deg.
TEST(ReconstructReleaseOnly, BrilliantFromFourTurnedPhotosEveryFacet) {
  const testing::BrilliantCase c = testing::brilliant_case(0.5, 1, 4);
  const ReconstructResult fit = reconstruct(c.cad, c.photos, ReconstructOptions{});
  EXPECT_LT(compare_in_rig(fit.fitted, fit.fitted_pose[0], c.truth, c.pose).worst_normal_deg, 0.05);
  for (const FacetDeviation& d : fit.deviations) EXPECT_FALSE(normal_held(fit, d.name)) << d.name;
}

// Two photos at 0.4 deg, seed 1: at the end one trace meets upper girdle facet 9, the true
// path's detection taken by a sibling path's sliver predicted 4x dimmer (its flux uncertain
// by 2 decades), and the fit put the facet 0.43 deg off to land it there exactly, called
// determined. One trace's two coordinates fit any normal and only its flux can check it:
// the facet is held and reported, and every normal called determined is within 0.05 deg.
TEST(ReconstructReleaseOnly, BrilliantFromTwoPhotosHoldsANormalOneTraceAloneWouldSet) {
  const testing::BrilliantCase c = testing::brilliant_case(0.4, 1, 2);
  const ReconstructResult fit = reconstruct(c.cad, c.photos, ReconstructOptions{});
  for (const FacetDifference& f :
       compare_in_rig(fit.fitted, fit.fitted_pose[0], c.truth, c.pose).facets)
    EXPECT_TRUE(normal_held(fit, f.name) || f.normal_deg < 0.05) << f.name << " " << f.normal_deg;
  // The held normal is the upper girdle facet that trace alone would set, and no more are
  // held than the 1-2 one photo leaves undetermined: two photos determine at least as much.
  EXPECT_FALSE(held_normals(fit).empty());
  expect_few_upper_girdle_normals_held(fit, 2);
}

TEST(ReconstructReleaseOnly, BrilliantFromThreePhotosConvergesToTheDetectorNoise) {
  const testing::BrilliantCase c = testing::brilliant_case(0.5, 3, 3);
  const ReconstructResult fit = reconstruct(c.cad, c.photos, ReconstructOptions{});
  EXPECT_LT(fit.rms_px, 0.2);
  EXPECT_GT(fit.matched, 0.9 * c.true_traces);
  EXPECT_LT(compare_in_rig(fit.fitted, fit.fitted_pose[0], c.truth, c.pose).worst_normal_deg, 0.05);
}

TEST(Reconstruct, RefusesInputsThatCannotBeFitted) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  EXPECT_THROW(reconstruct(cad, {}, {}), InputError);
  PhotoObservation empty;
  empty.name = "empty.png";
  empty.rig = rig;
  EXPECT_THROW(reconstruct(cad, {empty}, {}), InputError);
  // (Detections nowhere near any predicted trace are fitted and reported unreliable:
  // fit_status_test.cc.)
  DetectedTrace d;
  d.pixel = Eigen::Vector2d(5, 5);
  d.sigma_px = 0.1;
  d.flux = 1;
  // A distance accuracy that is not one.
  PhotoObservation one = empty;
  one.detected.push_back(d);
  ReconstructOptions bad;
  bad.flux_distance_sigma_mm = -0.01;
  EXPECT_THROW(reconstruct(cad, {one}, bad), InputError);
}

}  // namespace
}  // namespace facetlab::inverse
