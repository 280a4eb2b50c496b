#include "inverse/fit_consistency.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>

#include "inverse/chi_square.h"

namespace facetlab::inverse {
namespace {

// The whitened residuals (no loss function) and their dense Jacobian in the variable blocks'
// tangent spaces, with each trace's first row (-1: left out).
struct Linearised {
  Eigen::VectorXd residuals;
  Eigen::MatrixXd jacobian;
  std::vector<int> trace_row;
};

bool linearise(ceres::Problem* problem, const std::vector<ceres::ResidualBlockId>& trace_blocks,
               Linearised* out) {
  ceres::Problem::EvaluateOptions options;
  std::vector<double*> blocks;
  problem->GetParameterBlocks(&blocks);
  for (double* block : blocks)
    if (!problem->IsParameterBlockConstant(block)) options.parameter_blocks.push_back(block);
  problem->GetResidualBlocks(&options.residual_blocks);
  options.apply_loss_function = false;
  options.num_threads = 1;
  std::map<ceres::ResidualBlockId, int> first_row;
  int rows = 0;
  for (ceres::ResidualBlockId id : options.residual_blocks) {
    first_row[id] = rows;
    rows += problem->GetCostFunctionForResidualBlock(id)->num_residuals();
  }
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  if (!problem->Evaluate(options, nullptr, &residuals, nullptr, &crs)) return false;
  out->residuals = Eigen::Map<const Eigen::VectorXd>(residuals.data(), residuals.size());
  out->jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k)
      out->jacobian(r, crs.cols[k]) = crs.values[k];
  out->trace_row.clear();
  for (ceres::ResidualBlockId id : trace_blocks) out->trace_row.push_back(id ? first_row[id] : -1);
  return out->residuals.allFinite() && out->jacobian.allFinite();
}

// The deletion statistic of the rows of `traces` (2 per trace). H_gg = B B^T with
// B = J_g L^-T (N = J^T J = L L^T) has rank <= the parameter count p, so everything is done
// in p dimensions: the eigenpairs (s_i, v_i) of C = B^T B give H_gg's non-zero eigenvalues
// s_i on q_i = B v_i / sqrt(s_i), where I - H_gg has 1 - s_i; elsewhere it is 1. Cost
// O(n p^2) for a group of n residuals instead of O(n^3).
GroupConsistency group_check(const Linearised& lin, const Eigen::LLT<Eigen::MatrixXd>& normal,
                             const std::vector<int>& traces, double noise_scale) {
  GroupConsistency check;
  std::vector<int> rows;
  for (int t : traces) {
    if (lin.trace_row[t] < 0) continue;
    rows.push_back(lin.trace_row[t]);
    rows.push_back(lin.trace_row[t] + 1);
    ++check.traces;
  }
  if (rows.empty()) return check;
  const int n = static_cast<int>(rows.size());
  const Eigen::Index p = lin.jacobian.cols();
  Eigen::MatrixXd jacobian_g(n, p);
  Eigen::VectorXd residual_g(n);
  for (int i = 0; i < n; ++i) {
    jacobian_g.row(i) = lin.jacobian.row(rows[i]);
    residual_g[i] = lin.residuals[rows[i]] / noise_scale;
  }
  const auto lower = normal.matrixL();
  // C = L^-1 (J_g^T J_g) L^-T, and B^T r = L^-1 J_g^T r.
  const Eigen::MatrixXd half = lower.solve(jacobian_g.transpose() * jacobian_g);
  const Eigen::MatrixXd c = lower.solve(half.transpose());
  const Eigen::VectorXd b_r = lower.solve(jacobian_g.transpose() * residual_g);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (c + c.transpose()));
  check.chi2 = residual_g.squaredNorm();
  check.dof = n;
  for (Eigen::Index k = 0; k < p; ++k) {
    const double explained = eigen.eigenvalues()[k];
    if (!(explained > 1e-12)) continue;
    const double along2 = std::pow(eigen.eigenvectors().col(k).dot(b_r), 2) / explained;
    const double unexplained = 1.0 - explained;
    if (unexplained < kMinUnexplained) {
      check.chi2 -= along2;  // a direction the group fits alone: no test of the rest
      --check.dof;
    } else {
      check.chi2 += along2 * (1.0 / unexplained - 1.0);
    }
  }
  check.chi2 = std::max(0.0, check.chi2);
  check.p_value = check.dof > 0 ? chi_square_upper_tail(check.chi2, check.dof) : 1.0;
  return check;
}

}  // namespace

FitConsistency leave_out_consistency(const ProblemSetup& setup,
                                     const std::vector<MatchedTrace>& matched,
                                     FitParameters parameters, double noise_scale) {
  FitConsistency result;
  if (matched.empty() || !(noise_scale > 0)) return result;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const Blocks blocks = blocks_of(&parameters);
  std::vector<ceres::ResidualBlockId> trace_blocks;
  build_problem(setup, matched, blocks, &problem, &trace_blocks);
  Linearised lin;
  if (!linearise(&problem, trace_blocks, &lin)) return result;
  // The priors keep J^T J positive definite.
  const Eigen::LLT<Eigen::MatrixXd> normal(lin.jacobian.transpose() * lin.jacobian);
  if (normal.info() != Eigen::Success) return result;
  result.valid = true;

  const std::size_t facets = setup.cad->facets.size();
  std::vector<std::vector<int>> by_facet(facets), by_photo(setup.photos->size());
  for (std::size_t t = 0; t < matched.size(); ++t) {
    std::vector<bool> met(facets, false);
    for (int f : matched[t].beam.path)
      if (!met[f]) met[f] = true, by_facet[f].push_back(static_cast<int>(t));
    by_photo[matched[t].photo].push_back(static_cast<int>(t));
  }
  for (std::size_t f = 0; f < facets; ++f) {
    result.facets.push_back(group_check(lin, normal, by_facet[f], noise_scale));
    result.facets.back().name = setup.cad->facets[f].name;
  }
  if (by_photo.size() >= 2)
    for (std::size_t p = 0; p < by_photo.size(); ++p) {
      result.photos.push_back(group_check(lin, normal, by_photo[p], noise_scale));
      result.photos.back().name = "photo_" + std::to_string(p + 1);
    }
  return result;
}

}  // namespace facetlab::inverse
