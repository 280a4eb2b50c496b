#include "inverse/fit_problem.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "inverse/priors.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

void add_priors(const ProblemSetup& setup, const Blocks& blocks, ceres::Problem* problem) {
  const PriorSigmas& s = setup.options->prior;
  for (std::size_t i = 0; i < blocks.normals.size(); ++i) {
    problem->AddResidualBlock(
        BlockPrior<3>::Create(setup.prior->normals_in_stone[i], s.facet_normal_deg / kDegPerRad),
        nullptr, blocks.normals[i]);
    problem->SetManifold(blocks.normals[i], new ceres::SphereManifold<3>());
    problem->AddResidualBlock(
        BlockPrior<1>::Create({setup.prior->distances_mm[i]}, s.facet_distance_mm), nullptr,
        blocks.distances[i]);
  }
  add_photo_priors(setup, blocks, problem);
}

// The trace's flux against the prediction's, once the beams carry distance slopes (the
// distance rounds): what determines the distances that positions leave open.
void add_flux_residual(const ProblemSetup& setup, const MatchedTrace& m, const Blocks& blocks,
                       ceres::Problem* problem) {
  const double sigma_decades = setup.options->flux_sigma_decades;
  const DetectedTrace& detected = (*setup.photos)[m.photo].detected[m.detected];
  if (!(sigma_decades > 0) || m.beam.distance_slopes.empty() || detected.saturated ||
      !(detected.flux > 0) || !(m.beam.flux_w > 0) ||
      m.photo >= static_cast<int>(setup.log10_flux_scales.size()))
    return;
  std::vector<double*> parameter_blocks;
  for (const PredictedBeam::DistanceSlope& slope : m.beam.distance_slopes)
    parameter_blocks.push_back(blocks.distances[slope.facet]);
  const TraceFluxCost cost(m.beam, std::log10(detected.flux) - setup.log10_flux_scales[m.photo],
                           sigma_decades);
  problem->AddResidualBlock(TraceFluxCost::Create(cost),
                            new ceres::HuberLoss(setup.options->huber_scale_sigmas),
                            parameter_blocks);
}

void add_trace_residuals(const ProblemSetup& setup, const std::vector<MatchedTrace>& matched,
                         const Blocks& blocks, ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* trace_blocks) {
  if (trace_blocks) trace_blocks->assign(matched.size(), nullptr);
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const MatchedTrace& m = matched[i];
    const TracePositionCost cost = position_cost(setup, m);
    const std::vector<double*> parameter_blocks = position_blocks(cost, blocks, m.photo);
    // A path the current parameters do not allow (a refraction now beyond the critical
    // angle) cannot give a residual: leave the trace out until the next simulation.
    double residual[2];
    if (!cost(parameter_blocks.data(), residual)) continue;
    const ceres::ResidualBlockId id = problem->AddResidualBlock(
        TracePositionCost::Create(cost), trace_loss(setup, cost.sigma_px()), parameter_blocks);
    if (trace_blocks) (*trace_blocks)[i] = id;
    add_flux_residual(setup, m, blocks, problem);
  }
}

}  // namespace

void add_photo_priors(const ProblemSetup& setup, const Blocks& blocks, ceres::Problem* problem) {
  const PriorSigmas& s = setup.options->prior;
  for (std::size_t p = 0; p < blocks.seat_rotations.size(); ++p) {
    problem->AddResidualBlock(BlockPrior<3>::Create({0, 0, 0}, s.seat_tilt_deg / kDegPerRad),
                              nullptr, blocks.seat_rotations[p]);
    problem->AddResidualBlock(BlockPrior<3>::Create({0, 0, 0}, s.seat_offset_mm), nullptr,
                              blocks.seat_offsets[p]);
    if (s.laser_tilt_fitted()) {
      problem->AddResidualBlock(BlockPrior<2>::Create({0, 0}, s.laser_tilt_deg / kDegPerRad),
                                nullptr, blocks.laser_tilts[p]);
    } else {
      // Added here so that it exists even for a photo no trace of which is matched.
      problem->AddParameterBlock(blocks.laser_tilts[p], 2);
      problem->SetParameterBlockConstant(blocks.laser_tilts[p]);
    }
  }
}

ceres::LossFunction* trace_loss(const ProblemSetup& setup, double sigma_px) {
  const ReconstructOptions& o = *setup.options;
  if (setup.cauchy_scale_px > 0)
    return new ceres::CauchyLoss(std::max(o.huber_scale_sigmas, setup.cauchy_scale_px / sigma_px));
  return new ceres::HuberLoss(o.huber_scale_sigmas);
}

TracePositionCost position_cost(const ProblemSetup& setup, const MatchedTrace& m) {
  const PhotoObservation& photo = (*setup.photos)[m.photo];
  const DetectedTrace& detected = photo.detected[m.detected];
  const double sigma_px = std::max(setup.options->min_sigma_px, detected.sigma_px);
  const double n_stone = setup.cad->material.refractive_index.at(photo.rig.laser.wavelength_nm);
  return TracePositionCost(&photo.rig, seat_base_rotation(photo.rig, photo.turn_deg), m.beam,
                           detected.pixel, sigma_px, n_stone);
}

SolveOutcome run_solver(const ReconstructOptions& options, ceres::Problem* problem) {
  ceres::Solver::Options solver_options;
  // The Jacobian is sparse: a trace depends on its path's few facets and its photo's seat
  // and laser, ~36 of a brilliant's ~240 parameters. Normal equations in Eigen's sparse
  // Cholesky (the priors keep them positive definite) made the brilliant fits 15-21 % and
  // the chaton's 10 % faster than DENSE_QR. Free-facet fits gave the same results to the
  // printed digit; cut-model fits, whose Jacobian is dense in the cut's values, moved by at
  // most 5e-5 of a value. SuiteSparse's Cholesky was a little slower than Eigen's on
  // problems this small (docs/performance.md, reconstruct_bench).
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  solver_options.max_num_iterations = options.max_solver_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, problem, &summary);
  SolveOutcome outcome;
  outcome.iterations = static_cast<int>(summary.iterations.size());
  outcome.usable = summary.IsSolutionUsable();
  outcome.report = summary.BriefReport();
  return outcome;
}

Blocks blocks_of(FitParameters* p) {
  Blocks b;
  for (auto& n : p->normals_in_stone) b.normals.push_back(n.data());
  for (double& d : p->distances_mm) b.distances.push_back(&d);
  for (SeatPose& s : p->seats) {
    b.seat_rotations.push_back(s.rotation_aa.data());
    b.seat_offsets.push_back(s.offset_mm.data());
  }
  for (auto& tilt : p->laser_tilts_rad) b.laser_tilts.push_back(tilt.data());
  return b;
}

std::vector<double*> position_blocks(const TracePositionCost& cost, const Blocks& blocks,
                                     int photo) {
  std::vector<double*> parameter_blocks;
  for (int facet : cost.facets()) {
    parameter_blocks.push_back(blocks.normals[facet]);
    parameter_blocks.push_back(blocks.distances[facet]);
  }
  parameter_blocks.push_back(blocks.seat_rotations[photo]);
  parameter_blocks.push_back(blocks.seat_offsets[photo]);
  parameter_blocks.push_back(blocks.laser_tilts[photo]);
  for (int facet : cost.extra_distance_facets())
    parameter_blocks.push_back(blocks.distances[facet]);
  return parameter_blocks;
}

std::vector<double*> tied_model_blocks(const std::vector<double*>& value_blocks,
                                       const Blocks& blocks, int photo) {
  std::vector<double*> parameter_blocks = value_blocks;
  parameter_blocks.push_back(blocks.seat_rotations[photo]);
  parameter_blocks.push_back(blocks.seat_offsets[photo]);
  parameter_blocks.push_back(blocks.laser_tilts[photo]);
  return parameter_blocks;
}

void build_problem(const ProblemSetup& setup, const std::vector<MatchedTrace>& matched,
                   const Blocks& blocks, ceres::Problem* problem,
                   std::vector<ceres::ResidualBlockId>* trace_blocks) {
  add_priors(setup, blocks, problem);
  add_trace_residuals(setup, matched, blocks, problem, trace_blocks);
  for (int facet : setup.held.normals) problem->SetParameterBlockConstant(blocks.normals[facet]);
  for (int facet : setup.held.distances)
    problem->SetParameterBlockConstant(blocks.distances[facet]);
  if (!setup.options->fit_distances || !setup.distances_free)
    for (double* block : blocks.distances) problem->SetParameterBlockConstant(block);
}

SolveOutcome solve(const ProblemSetup& setup, const std::vector<MatchedTrace>& matched,
                   FitParameters* parameters, FitCovariance* covariance) {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const Blocks blocks = blocks_of(parameters);
  build_problem(setup, matched, blocks, &problem, nullptr);

  const SolveOutcome outcome = run_solver(*setup.options, &problem);
  if (covariance)
    *covariance =
        compute_fit_covariance(&problem, blocks.normals, blocks.distances, blocks.seat_rotations,
                               blocks.seat_offsets, blocks.laser_tilts);
  return outcome;
}

HeldFacets undetermined_facets(const FitCovariance& covariance, std::size_t facets,
                               const ReconstructOptions& options) {
  HeldFacets held;
  const double ratio = options.determined_ratio;
  for (std::size_t i = 0; i < facets; ++i) {
    const int facet = static_cast<int>(i);
    if (covariance.normal_tangent_sigma_rad(i) * kDegPerRad >
        ratio * options.prior.facet_normal_deg)
      held.normals.insert(facet);
    if (covariance.distance_sigma_mm(i) > ratio * options.prior.facet_distance_mm)
      held.distances.insert(facet);
  }
  return held;
}

void reset_held_to_prior(const HeldFacets& held, const FitParameters& prior,
                         FitParameters* parameters) {
  for (int facet : held.normals)
    parameters->normals_in_stone[facet] = prior.normals_in_stone[facet];
  for (int facet : held.distances) parameters->distances_mm[facet] = prior.distances_mm[facet];
}

}  // namespace facetlab::inverse
