#include "inverse/cut_fit.h"

#include <ceres/ceres.h>

#include <cmath>

#include "inverse/cut_trace_cost.h"
#include "inverse/priors.h"

namespace facetlab::inverse {
namespace {

// The finite-difference step of the planes' derivatives, in each value's own unit (deg, %,
// mm): the planes are smooth, and 1e-5 keeps rounding (1e-16 / 1e-5) and curvature
// (1e-10) errors far below the sigmas propagated.
constexpr double kValueStep = 1e-5;

struct PlaneJacobian {
  Eigen::MatrixXd normal;       // 3 x values
  Eigen::RowVectorXd distance;  // 1 x values
};

std::vector<PlaneJacobian> plane_jacobians(const CutModel& model,
                                           const std::vector<double>& values) {
  const std::size_t k = values.size();
  const std::size_t facets = model.planes(values).size();
  std::vector<PlaneJacobian> jacobians(facets,
                                       {Eigen::MatrixXd::Zero(3, k), Eigen::RowVectorXd::Zero(k)});
  for (std::size_t v = 0; v < k; ++v) {
    std::vector<double> up = values, down = values;
    up[v] += kValueStep;
    down[v] -= kValueStep;
    const auto planes_up = model.planes(up), planes_down = model.planes(down);
    for (std::size_t i = 0; i < facets; ++i) {
      jacobians[i].normal.col(v) =
          (planes_up[i].normal - planes_down[i].normal) / (2.0 * kValueStep);
      jacobians[i].distance(v) =
          (planes_up[i].distance_mm - planes_down[i].distance_mm) / (2.0 * kValueStep);
    }
  }
  return jacobians;
}

// The joint covariance of the cut values, every photo's seat rotation and offset, and,
// when fitted, every photo's laser tilt, in that order; held values get their prior
// variance.
bool joint_covariance(ceres::Problem* problem, const std::vector<double*>& value_blocks,
                      const Blocks& blocks, const CutModel& model, const std::set<int>& held,
                      bool laser_free, Eigen::MatrixXd* joint) {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  std::vector<const double*> all;
  for (std::size_t v = 0; v < value_blocks.size(); ++v)
    if (!held.count(static_cast<int>(v))) all.push_back(value_blocks[v]);
  for (std::size_t p = 0; p < blocks.seat_rotations.size(); ++p) {
    all.push_back(blocks.seat_rotations[p]);
    all.push_back(blocks.seat_offsets[p]);
  }
  if (laser_free) all.insert(all.end(), blocks.laser_tilts.begin(), blocks.laser_tilts.end());
  if (!covariance.Compute(all, problem)) return false;
  const int photos = static_cast<int>(blocks.seat_rotations.size());
  const int free_values = static_cast<int>(all.size()) - (laser_free ? 3 : 2) * photos;
  const int size = free_values + (laser_free ? 8 : 6) * photos;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> free(size, size);
  if (!covariance.GetCovarianceMatrix(all, free.data())) return false;
  // Scatter into the full order: every value (held ones too), then the seats and lasers.
  const int k = static_cast<int>(value_blocks.size());
  std::vector<int> slot;
  for (int v = 0; v < k; ++v)
    if (!held.count(v)) slot.push_back(v);
  for (int s = 0; s < size - free_values; ++s) slot.push_back(k + s);
  *joint = Eigen::MatrixXd::Zero(k + size - free_values, k + size - free_values);
  for (int a = 0; a < size; ++a)
    for (int b = 0; b < size; ++b) (*joint)(slot[a], slot[b]) = free(a, b);
  for (int v : held) (*joint)(v, v) = model.prior_sigmas[v] * model.prior_sigmas[v];
  return true;
}

FitCovariance propagate_to_facets(const CutModel& model, const std::vector<double>& values,
                                  const Eigen::MatrixXd& joint, int photos, bool laser_free) {
  const int k = static_cast<int>(values.size());
  const Eigen::MatrixXd c_values = joint.topLeftCorner(k, k);
  FitCovariance out;
  out.valid = true;
  for (const PlaneJacobian& j : plane_jacobians(model, values)) {
    out.normal.push_back(j.normal * c_values * j.normal.transpose());
    out.distance.push_back((j.distance * c_values * j.distance.transpose())(0, 0));
    out.normal_seat_rotation.push_back(j.normal * joint.block(0, k, k, 3));
    out.distance_seat_offset.push_back(j.distance * joint.block(0, k + 3, k, 3));
  }
  for (int p = 0; p < photos; ++p) {
    out.seat_rotation.push_back(joint.block<3, 3>(k + 6 * p, k + 6 * p));
    out.seat_offset.push_back(joint.block<3, 3>(k + 6 * p + 3, k + 6 * p + 3));
    const int tilt = k + 6 * photos + 2 * p;
    out.laser_tilt.push_back(laser_free ? Eigen::Matrix2d(joint.block<2, 2>(tilt, tilt))
                                        : Eigen::Matrix2d::Zero());
  }
  return out;
}

}  // namespace

double CutCovariance::sigma(std::size_t value) const {
  if (!valid || static_cast<Eigen::Index>(value) >= values.rows()) return INFINITY;
  return std::sqrt(std::max(0.0, values(value, value)));
}

void set_facets_from_cut(const CutModel& model, const std::vector<double>& cut_values,
                         FitParameters* parameters) {
  const std::vector<forward::Plane<double>> planes = model.planes(cut_values);
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const Eigen::Vector3d& n = planes[i].normal;
    parameters->normals_in_stone[i] = {n.x(), n.y(), n.z()};
    parameters->distances_mm[i] = planes[i].distance_mm;
  }
}

SolveOutcome solve_cut(const ProblemSetup& setup, const CutModel& model,
                       const std::vector<MatchedTrace>& matched, const std::set<int>& held,
                       std::vector<double>* cut_values, FitParameters* parameters,
                       CutCovariance* covariance) {
  ceres::Problem problem;
  const Blocks blocks = blocks_of(parameters);
  std::vector<double*> value_blocks;
  for (std::size_t v = 0; v < cut_values->size(); ++v) {
    value_blocks.push_back(&(*cut_values)[v]);
    problem.AddResidualBlock(BlockPrior<1>::Create({model.cad_values[v]}, model.prior_sigmas[v]),
                             nullptr, value_blocks.back());
  }
  add_photo_priors(setup, blocks, &problem);
  for (const MatchedTrace& m : matched) {
    const TracePositionCost position = position_cost(setup, m);
    const CutPositionCost cost(position, &model);
    const std::vector<double*> parameter_blocks = tied_model_blocks(value_blocks, blocks, m.photo);
    double residual[2];
    if (!cost(parameter_blocks.data(), residual)) continue;  // path no longer allowed
    problem.AddResidualBlock(CutPositionCost::Create(cost), trace_loss(setup, position.sigma_px()),
                             parameter_blocks);
  }
  for (int v : held) problem.SetParameterBlockConstant(value_blocks[v]);
  const SolveOutcome outcome = run_solver(*setup.options, &problem);
  set_facets_from_cut(model, *cut_values, parameters);
  if (covariance) {
    *covariance = CutCovariance{};
    Eigen::MatrixXd joint;
    const bool laser_free = setup.options->prior.laser_tilt_fitted();
    if (joint_covariance(&problem, value_blocks, blocks, model, held, laser_free, &joint)) {
      covariance->valid = true;
      covariance->values = joint.topLeftCorner(cut_values->size(), cut_values->size());
      covariance->facets = propagate_to_facets(
          model, *cut_values, joint, static_cast<int>(blocks.seat_rotations.size()), laser_free);
    }
  }
  return outcome;
}

std::set<int> undetermined_cut_values(const CutModel& model, const CutCovariance& covariance,
                                      const ReconstructOptions& options) {
  std::set<int> held;
  for (std::size_t v = 0; v < model.names.size(); ++v)
    if (covariance.sigma(v) > options.determined_ratio * model.prior_sigmas[v])
      held.insert(static_cast<int>(v));
  return held;
}

std::vector<FittedParameter> cut_value_parameters(const CutModel& model,
                                                  const std::vector<double>& values,
                                                  const CutCovariance& covariance,
                                                  const std::set<int>& held) {
  std::vector<FittedParameter> out;
  for (std::size_t v = 0; v < model.names.size(); ++v) {
    FittedParameter p;
    p.name = model.report_prefix() + model.names[v];
    p.value = values[v];
    p.sigma = covariance.sigma(v);
    p.prior_sigma = model.prior_sigmas[v];
    p.determined = !held.count(static_cast<int>(v));
    out.push_back(p);
  }
  return out;
}

}  // namespace facetlab::inverse
