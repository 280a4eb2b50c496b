#include "inverse/beam_path.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "forward/tracer.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/prediction.h"
#include "inverse/trace_cost.h"
#include "render/photo_renderer.h"
#include "tests/inverse/fit_fixtures.h"

namespace facetlab::inverse {
namespace {

using testing::chaton_8mm;
using testing::lab_rig;
using testing::tilted_pose;

forward::TraceResult trace_on_rig(const forward::Stone& stone, const forward::StonePose& pose,
                                  const rig::Rig& rig, const forward::TraceLimits& limits) {
  forward::Scene scene = rig::scene_for_rig(rig);
  scene.stone_pose = pose;
  scene.limits = limits;
  return forward::trace_scene(stone, scene);
}

PredictionOptions test_prediction_options() {
  PredictionOptions options;
  options.limits = {8, 1e-5, 0.0, 200'000};
  return options;
}

// The central ray, followed forward along each predicted beam's path, must leave through
// the tracer's exit centroid in the tracer's exit direction: the tracer (beam polygons,
// forward/tracer.cc) and beam_path.h (one ray, reversed then forward) are independent
// implementations of the same reflections and refractions.
TEST(BeamPath, CentralRayLeavesThroughTheExitCentroid) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = chaton_8mm();
  const forward::StonePose pose = tilted_pose(rig, 0.4, 30.0, Eigen::Vector3d(0.03, -0.02, 0.01));
  const PredictionOptions options = test_prediction_options();
  const std::vector<PredictedBeam> beams = predict_traces(stone, pose, rig, options);
  const forward::TraceResult result = trace_on_rig(stone, pose, rig, options.limits);
  ASSERT_GT(beams.size(), 50u);
  std::vector<forward::Plane<double>> planes;
  for (const forward::Facet& f : stone.facets) {
    const Eigen::Vector3d n = pose.rig_from_stone_rotation * f.normal_in_stone;
    planes.push_back({n, f.distance_mm + n.dot(pose.rig_from_stone_translation_mm)});
  }
  const double n_stone = stone.material.index_at(rig.laser.wavelength_nm);
  double worst_point_mm = 0, worst_direction = 0;
  for (const PredictedBeam& beam : beams) {
    const forward::ExitBeam& exit = result.exit_beams[beam.exit_beam];
    Ray<double> ray{beam.start_in_rig, beam.start_direction_in_rig};
    ASSERT_TRUE(follow_path(planes, beam.path, beam.events, n_stone, &ray));
    // The tracer's centroid is a point of the beam's central line (not always on the facet).
    const Eigen::Vector3d offset = exit.centroid_in_rig - ray.origin_in_rig;
    worst_point_mm = std::max(worst_point_mm, offset.cross(ray.direction_in_rig).norm());
    worst_direction =
        std::max(worst_direction, (ray.direction_in_rig - exit.direction_in_rig).norm());
  }
  EXPECT_LT(worst_point_mm, 1e-9);
  EXPECT_LT(worst_direction, 1e-12);
}

// The predicted pixel is the trace's energy centroid in the image; the renderer
// (render::render_light, cells of <= 1 px, bilinear splats) computes the same quantity its
// own way. They agree to the discretisation of both, far below a detector's precision.
TEST(BeamPathReleaseOnly, PredictedPixelIsTheRenderedEnergyCentroid) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = chaton_8mm();
  const PredictionOptions options = test_prediction_options();
  const std::vector<PredictedBeam> beams = predict_traces(stone, rig.stone_pose, rig, options);
  const forward::TraceResult result = trace_on_rig(stone, rig.stone_pose, rig, options.limits);
  render::RenderOptions render;
  render.blur_sigma_px = 0.5;
  render.max_cell_px = 0.5;
  const render::RenderedLight light = render::render_light(rig, result, render);
  double worst_px = 0;
  int compared = 0;
  for (const PredictedBeam& beam : beams) {
    const render::RenderedTrace& trace = light.traces[beam.exit_beam];
    // Only traces wholly in the image and clear of the hole have an unclipped centroid.
    if (!trace.pixel || trace.outside_w > 0 || trace.hole_w > 0) continue;
    worst_px = std::max(worst_px, (*trace.pixel - beam.pixel).norm());
    ++compared;
  }
  EXPECT_GT(compared, 50);
  EXPECT_LT(worst_px, 0.01);
}

// The CAD chaton on the lab rig, its predicted beams and the fit parameters that made them.
struct PredictedChaton {
  rig::Rig rig = lab_rig();
  forward::Stone stone = chaton_8mm();
  std::vector<PredictedBeam> beams =
      predict_traces(stone, rig.stone_pose, rig, test_prediction_options());
  FitParameters parameters = initial_parameters(stone, 1);
  double n_stone = stone.material.index_at(rig.laser.wavelength_nm);

  // The beam's position cost with the detection at its predicted pixel.
  TracePositionCost cost_at_prediction(const PredictedBeam& beam) const {
    return TracePositionCost(&rig, seat_base_rotation(rig, 0.0), beam, beam.pixel, 0.1, n_stone);
  }
};

// The cost at the parameters that made the prediction is the prediction itself: with the
// detection placed at the predicted pixel the residual vanishes (the correction closes the
// gap between the central ray and the energy centroid exactly).
TEST(TracePositionCost, ResidualIsZeroAtThePredictionAndJacobiansMatchNumeric) {
  PredictedChaton chaton;
  int checked = 0;
  for (std::size_t b = 0; b < chaton.beams.size(); b += 7) {
    const PredictedBeam& beam = chaton.beams[b];
    const TracePositionCost cost = chaton.cost_at_prediction(beam);
    std::unique_ptr<ceres::CostFunction> function(TracePositionCost::Create(cost));
    const std::vector<double*> blocks = position_blocks(cost, blocks_of(&chaton.parameters), 0);
    double residuals[2];
    ASSERT_TRUE(function->Evaluate(blocks.data(), residuals, nullptr));
    EXPECT_NEAR(residuals[0], 0.0, 1e-7) << beam.events;
    EXPECT_NEAR(residuals[1], 0.0, 1e-7) << beam.events;

    // Jacobians against central differences in the ambient coordinates (the manifold's
    // plus only projects them).
    const std::vector<int32_t>& sizes = function->parameter_block_sizes();
    std::vector<std::vector<double>> jacobians(blocks.size());
    std::vector<double*> jacobian_ptrs;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      jacobians[k].resize(2 * sizes[k]);
      jacobian_ptrs.push_back(jacobians[k].data());
    }
    ASSERT_TRUE(function->Evaluate(blocks.data(), residuals, jacobian_ptrs.data()));
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      for (int c = 0; c < sizes[k]; ++c) {
        const double h = 1e-6;
        const double saved = blocks[k][c];
        double plus[2], minus[2];
        blocks[k][c] = saved + h;
        ASSERT_TRUE(function->Evaluate(blocks.data(), plus, nullptr));
        blocks[k][c] = saved - h;
        ASSERT_TRUE(function->Evaluate(blocks.data(), minus, nullptr));
        blocks[k][c] = saved;
        for (int r = 0; r < 2; ++r) {
          const double numeric = (plus[r] - minus[r]) / (2 * h);
          const double automatic = jacobians[k][r * sizes[k] + c];
          // Central differences err by O(h^2 f'''), far below this tolerance.
          EXPECT_NEAR(automatic, numeric, 1e-4 * std::max(1.0, std::abs(numeric)))
              << beam.events << " block " << k << " coordinate " << c << " residual " << r;
        }
      }
    }
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

// Every predicted beam, not a sample: the cost maps each event of a path to its facet's
// blocks, and paths that meet one facet twice (internal reflections going round the stone)
// must find that facet's one block both times. At the parameters of the prediction the
// residual vanishes for each of them. A beam whose events do not fit its path is refused
// when the cost is made, not when Ceres evaluates it.
TEST(TracePositionCost, EveryPathEvenOneThatMeetsAFacetTwiceLandsOnItsPrediction) {
  PredictedChaton chaton;
  int meeting_a_facet_twice = 0;
  for (const PredictedBeam& beam : chaton.beams) {
    const TracePositionCost cost = chaton.cost_at_prediction(beam);
    if (cost.facets().size() < beam.path.size()) ++meeting_a_facet_twice;
    std::unique_ptr<ceres::CostFunction> function(TracePositionCost::Create(cost));
    const std::vector<double*> blocks = position_blocks(cost, blocks_of(&chaton.parameters), 0);
    double residuals[2];
    ASSERT_TRUE(function->Evaluate(blocks.data(), residuals, nullptr)) << beam.events;
    EXPECT_NEAR(residuals[0], 0.0, 1e-7) << beam.events;
    EXPECT_NEAR(residuals[1], 0.0, 1e-7) << beam.events;
  }
  EXPECT_GT(meeting_a_facet_twice, 0);

  PredictedBeam malformed = chaton.beams.front();
  malformed.events.pop_back();
  EXPECT_THROW(chaton.cost_at_prediction(malformed), std::invalid_argument);
}

// The cost's rotation of a photo is the seat's angle-axis rotation after the base
// rotation (the seat's turn), as Eigen's own angle-axis builds it; at a zero seat rotation,
// where the fit starts, its derivative is the closed form d(R v)/d(aa) = -[v]x (R v = v +
// aa x v to first order).
TEST(BeamPath, RigFromStoneRotationIsTheSeatAfterTheBaseAndDifferentiatesThroughZero) {
  const rig::Rig rig = lab_rig();
  for (double turn_deg : {0.0, 22.5, 200.0}) {
    const Eigen::Matrix3d base = seat_base_rotation(rig, turn_deg);
    for (const Eigen::Vector3d& aa :
         {Eigen::Vector3d(0.01, -0.02, 0.3), Eigen::Vector3d(-1.1, 0.4, 0.2)}) {
      const Eigen::Matrix3d expected =
          Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix() * base;
      const Eigen::Matrix3d got = rig_from_stone_rotation(base, aa.data());
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-14) << turn_deg;
    }
  }

  using Jet = ceres::Jet<double, 3>;
  const Jet zero_aa[3] = {Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2)};
  const Mat3<Jet> rotation = rig_from_stone_rotation(Eigen::Matrix3d::Identity(), zero_aa);
  const Eigen::Vector3d v(0.3, -0.5, 0.8);
  const Vec3<Jet> turned = rotation * v.cast<Jet>();
  Eigen::Matrix3d minus_skew_v;
  minus_skew_v << 0, v.z(), -v.y(), -v.z(), 0, v.x(), v.y(), -v.x(), 0;
  for (int r = 0; r < 3; ++r) {
    EXPECT_DOUBLE_EQ(turned[r].a, v[r]);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(turned[r].v[c], minus_skew_v(r, c), 1e-15) << r << c;
  }
}

// A wedge of n = 1.5: the ray enters the bottom z = -10 along +z (normal incidence) and
// meets the top, whose normal is tilted by tilt_rad toward +x, at incidence tilt_rad.
std::vector<forward::Plane<double>> wedge(double tilt_rad) {
  return {{Eigen::Vector3d(0, 0, -1), 10.0},
          {Eigen::Vector3d(std::sin(tilt_rad), 0, std::cos(tilt_rad)), 0.0}};
}

// A path that cannot be followed is reported, never a NaN: an exit beyond the critical
// angle, events that do not fit the path, a facet that does not exist.
TEST(BeamPath, ImpossibleStepsAreRefused) {
  const double critical_rad = std::asin(1.0 / 1.5);
  const Ray<double> up{Eigen::Vector3d(0, 0, -20), Eigen::Vector3d::UnitZ()};
  Ray<double> ray = up;
  EXPECT_FALSE(follow_path(wedge(critical_rad + 1e-6), {0, 1}, "TT", 1.5, &ray));
  ray = up;
  EXPECT_FALSE(follow_path(wedge(0.3), {0, 1}, "TX", 1.5, &ray));
  ray = up;
  EXPECT_FALSE(follow_path(wedge(0.3), {0, 1}, "T", 1.5, &ray));
  ray = up;
  EXPECT_FALSE(follow_path(wedge(0.3), {0, 5}, "TT", 1.5, &ray));
}

// Just inside the critical angle the ray leaves grazing: Snell gives the exit angle
// asin(1.5 sin(theta)), and with cos^2 of it ~ 2 tan(theta_c) x 1e-9 the exit direction's
// component along the facet normal is tiny but finite.
TEST(BeamPath, ExitJustBelowTheCriticalAngleIsGrazing) {
  const double critical_rad = std::asin(1.0 / 1.5);
  const double tilt_rad = critical_rad - 1e-9;
  const auto planes = wedge(tilt_rad);
  Ray<double> ray{Eigen::Vector3d(0, 0, -20), Eigen::Vector3d::UnitZ()};
  ASSERT_TRUE(follow_path(planes, {0, 1}, "TT", 1.5, &ray));
  const double cos_exit = ray.direction_in_rig.dot(planes[1].normal);
  const double sin_exit = 1.5 * std::sin(tilt_rad);
  EXPECT_NEAR(cos_exit, std::sqrt(1.0 - sin_exit * sin_exit), 1e-7);
  EXPECT_GT(cos_exit, 0.0);
  EXPECT_NEAR(ray.direction_in_rig.norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace facetlab::inverse
