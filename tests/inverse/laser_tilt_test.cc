#include "inverse/laser_tilt.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/reconstruct.h"
#include "inverse/trace_cost.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;

TEST(LaserTilt, AxesRunAcrossTheBeam) {
  rig::Laser laser;  // along -z: the axes are rig x and y
  std::array<Eigen::Vector3d, 2> axes = laser_tilt_axes(laser);
  EXPECT_LT((axes[0] - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LT((axes[1] - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(0.3, -0.2, -1.0), Eigen::Vector3d(-1.0, 0.01, 0.02),
        Eigen::Vector3d(0.0, 1.0, 0.0)}) {
    laser.direction_in_rig = direction;
    axes = laser_tilt_axes(laser);
    const Eigen::Vector3d d = direction.normalized();
    EXPECT_NEAR(axes[0].norm(), 1.0, 1e-15);
    EXPECT_NEAR(axes[1].norm(), 1.0, 1e-15);
    EXPECT_NEAR(axes[0].dot(d), 0.0, 1e-15);
    EXPECT_NEAR(axes[1].dot(d), 0.0, 1e-15);
    EXPECT_NEAR(axes[0].dot(axes[1]), 0.0, 1e-15);
  }
}

// R(w) q - q against Eigen's rotation, on both sides of the small-angle branch, and exactly
// zero at no rotation (a fit with the tilt held gives the same bits as before the tilt).
TEST(LaserTilt, RotationChangeIsTheRotationMinusTheIdentity) {
  const Eigen::Vector3d q(3.0, -20.0, 7.5);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 0.9, -0.4).normalized();
  for (double angle : {1e-9, 9.9e-7, 1.01e-6, 1e-4, 5e-3, 0.3, 2.0}) {
    const Eigen::Vector3d expected = Eigen::AngleAxisd(angle, axis) * q - q;
    const Eigen::Vector3d change = rotation_change<double>(angle * axis, q);
    EXPECT_LT((change - expected).norm(), 1e-15 * q.norm() + 1e-13 * expected.norm()) << angle;
  }
  const Eigen::Vector3d zero = rotation_change<double>(Eigen::Vector3d::Zero(), q);
  EXPECT_EQ(zero, Eigen::Vector3d::Zero());
}

// At zero tilt (where the fit starts) the derivative is w x q's: [.]x q, by the series
// branch; the closed form's sqrt would give NaN there.
TEST(LaserTilt, RotationChangeHasItsDerivativeAtZero) {
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Vector3d q(3.0, -20.0, 7.5);
  const Vec3<Jet> w(Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2));
  const Vec3<Jet> change = rotation_change<Jet>(w, q.cast<Jet>());
  // d(w x q)/dw = -[q]x.
  Eigen::Matrix3d expected;
  expected << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(change[r].v[c], expected(r, c), 1e-15) << r << c;
}

// The forward tracer lit by the tilted laser (its own scene, every beam traced afresh) and
// the fit's model of the tilt (each beam's start on the nominal laser turned about the
// pivot, then followed along its path) put every trace on the same pixel.
TEST(LaserTilt, TheFitsTiltIsTheTracersTiltedLaser) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = chaton_8mm();
  const std::array<double, 2> tilt = {0.3 * kRadPerDeg, -0.2 * kRadPerDeg};
  PredictionOptions options;
  const std::vector<PredictedBeam> beams =
      predict_traces_with_laser_tilt(stone, rig.stone_pose, rig, tilt, options);
  const std::vector<PredictedBeam> untilted = predict_traces(stone, rig.stone_pose, rig, options);
  ASSERT_GT(beams.size(), 20u);
  const FitParameters parameters = initial_parameters(stone, 1);
  const double n_stone = stone.material.refractive_index.at(rig.laser.wavelength_nm);
  double largest_move_px = 0.0;
  for (const PredictedBeam& beam : beams) {
    EXPECT_LT((beam.start_direction_in_rig - rig.laser.direction_in_rig.normalized()).norm(),
              1e-15);
    Eigen::Vector2d pixel;
    ASSERT_TRUE(beam_pixel(rig, seat_base_rotation(rig, 0.0), beam, n_stone,
                           planes_in_stone(parameters), parameters.seats[0].rotation_aa.data(),
                           parameters.seats[0].offset_mm.data(), tilt.data(), &pixel));
    EXPECT_LT((pixel - beam.pixel).norm(), 1e-6) << path_names(stone, beam.path);
    for (const PredictedBeam& other : untilted)
      if (other.path == beam.path && other.events == beam.events)
        largest_move_px = std::max(largest_move_px, (other.pixel - beam.pixel).norm());
  }
  // The tilt is not lost on the way. The table's reflection turns with the laser, by
  // 0.36 deg: 120 mm x tan(0.36 deg) = 0.75 mm on lab_plane's screen, which its camera,
  // 175 mm away with f = 1100 px, sees at >= 4.7 px per mm (the screen is seen 37 deg
  // obliquely): >= 3.5 px. Refracted beams turn by more.
  EXPECT_GT(largest_move_px, 3.5);
}

// Ceres' derivative of a trace's pixel with respect to the tilt, at zero tilt and away from
// it, against central differences of the pixel.
TEST(LaserTilt, TracePixelDerivativeByTheTilt) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = chaton_8mm();
  const std::vector<PredictedBeam> beams =
      predict_traces(stone, rig.stone_pose, rig, PredictionOptions{});
  ASSERT_GT(beams.size(), 10u);
  const double n_stone = stone.material.refractive_index.at(rig.laser.wavelength_nm);
  for (const std::array<double, 2> at :
       {std::array<double, 2>{0.0, 0.0}, std::array<double, 2>{2e-3, -1e-3}}) {
    FitParameters parameters = initial_parameters(stone, 1);
    parameters.laser_tilts_rad[0] = at;
    int checked = 0;
    for (std::size_t b = 0; b < beams.size(); b += 4) {
      const TracePositionCost cost(&rig, seat_base_rotation(rig, 0.0), beams[b],
                                   Eigen::Vector2d::Zero(), 1.0, n_stone);
      std::vector<double*> blocks = position_blocks(cost, blocks_of(&parameters), 0);
      std::unique_ptr<ceres::CostFunction> function(TracePositionCost::Create(cost));
      const std::size_t tilt_block = 2 * cost.facets().size() + 2;
      ASSERT_EQ(function->parameter_block_sizes()[tilt_block], 2);
      std::vector<std::vector<double>> storage;
      std::vector<double*> jacobians;
      for (int size : function->parameter_block_sizes()) {
        storage.emplace_back(2 * size);
        jacobians.push_back(storage.back().data());
      }
      double residuals[2];
      // Away from zero a few paths end outside the image or in the laser's hole.
      if (!cost(blocks.data(), residuals)) continue;
      ASSERT_TRUE(function->Evaluate(blocks.data(), residuals, jacobians.data()));
      ++checked;
      for (int k = 0; k < 2; ++k) {
        const double step_rad = 1e-6;
        double up[2], down[2];
        parameters.laser_tilts_rad[0][k] = at[k] + step_rad;
        ASSERT_TRUE(cost(blocks.data(), up));
        parameters.laser_tilts_rad[0][k] = at[k] - step_rad;
        ASSERT_TRUE(cost(blocks.data(), down));
        parameters.laser_tilts_rad[0][k] = at[k];
        for (int r = 0; r < 2; ++r) {
          const double numeric = (up[r] - down[r]) / (2 * step_rad);
          // Row-major 2 x 2: residual r, tilt k.
          EXPECT_NEAR(storage[tilt_block][2 * r + k], numeric, 1e-5 * (1.0 + std::abs(numeric)))
              << "beam " << b << " tilt " << k << " residual " << r;
        }
      }
    }
    EXPECT_GT(checked, 5);
  }
}

// A photo taken with the laser 0.3 deg off the rig's direction: fitted as if the laser
// were the rig's, the facets take up the tilt and land off the truth; with the laser's
// direction among the fitted nuisances they land within the chaton target's 0.02 deg, and the tilt
// is found within its own sigma.
TEST(LaserTiltReleaseOnly, ATiltedLaserIsFoundAndLeavesTheFacetsTrue) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = chaton_8mm();
  const forward::Stone truth = testing::perturbed(cad, 0.5, 0.02, 11);
  const forward::StonePose pose =
      testing::tilted_pose(rig, 0.5, 70.0, Eigen::Vector3d(0.05, -0.03, 0.0));
  const std::array<double, 2> tilt = {0.25 * kRadPerDeg, -0.18 * kRadPerDeg};
  testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig_with_laser_tilt(rig, tilt), 0.1, 0.3, 0.3, 5);
  photo.observation.rig = rig;  // the rig as calibrated: the laser along its nominal axis

  ReconstructOptions options;
  const ReconstructResult blind = reconstruct(cad, {photo.observation}, options);
  const double blind_error_deg = testing::worst_rig_normal_error_deg(blind, truth, pose);
  EXPECT_GT(blind_error_deg, 0.05);

  options.prior.laser_tilt_deg = 1.0;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
  EXPECT_LT(fit.rms_px, 0.5);
  const char* axes[2] = {"x", "y"};
  for (int k = 0; k < 2; ++k) {
    const std::string name = std::string("photo_1.laser_tilt_") + axes[k] + "_deg";
    const auto found = std::find_if(fit.parameters.begin(), fit.parameters.end(),
                                    [&](const FittedParameter& p) { return p.name == name; });
    ASSERT_NE(found, fit.parameters.end()) << name;
    EXPECT_TRUE(found->determined) << name;
    EXPECT_LT(std::abs(found->value - tilt[k] / kRadPerDeg), 3.5 * found->sigma)
        << name << " " << found->value << " +- " << found->sigma;
  }
  std::printf("laser tilt: facets %.4f deg blind, %.4f deg with the tilt fitted\n", blind_error_deg,
              testing::worst_rig_normal_error_deg(fit, truth, pose));
}

}  // namespace
}  // namespace facetlab::inverse
