#include "inverse/reconstruct.h"

#include <gtest/gtest.h>

#include "forward/error.h"
#include "tests/inverse/fit_fixtures.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;
using testing::perturbed;
using testing::tilted_pose;

// Issue 6's chaton target: facets off by up to 0.5 deg and 20 um, the stone tilted 0.5 deg
// and 50 um off-centre on its seat, 30 % of the traces missing and 30 % spurious ones:
// every facet normal recovered within 0.02 deg, in the rig frame (the frame the photo
// measures; inverse/gauge.h).
TEST(Reconstruct, ChatonFacetsFromOnePhotoWithMissingAndSpuriousTraces) {
  const calib::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = perturbed(cad, 0.5, 0.02, 11);
  const forward::StonePose pose = tilted_pose(rig, 0.5, 70.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 5);
  ReconstructOptions options;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  // Most true traces are found again; a few stay unmatched where a spurious spot or a
  // neighbour sits closer than the final gate allows to decide.
  EXPECT_GT(fit.matched, 0.6 * photo.true_traces);
  // 0.1 px noise per axis is 0.14 px in the plane; the rest is the few spurious spots
  // within the final 3 px gate.
  EXPECT_LT(fit.rms_px, 0.5);
  EXPECT_GT(fit.rms_cad_px, 10.0);  // the CAD start was far off
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
}

TEST(Reconstruct, RefusesInputsThatCannotBeFitted) {
  const calib::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  EXPECT_THROW(reconstruct(cad, {}, {}), InputError);
  PhotoObservation empty;
  empty.name = "empty.png";
  empty.rig = rig;
  EXPECT_THROW(reconstruct(cad, {empty}, {}), InputError);
  // Detections nowhere near any predicted trace: nothing matches.
  PhotoObservation far = empty;
  DetectedTrace d;
  d.pixel = Eigen::Vector2d(5, 5);
  d.sigma_px = 0.1;
  d.flux = 1;
  far.detected.push_back(d);
  EXPECT_THROW(reconstruct(cad, {far}, {}), InputError);
}

}  // namespace
}  // namespace facetlab::inverse
