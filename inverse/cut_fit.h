#pragma once

// The fit pass of the cut model (inverse/cut_model.h): the CAD prior on every cut value and
// seat pose, a position residual per matched trace (inverse/cut_trace_cost.h), the same
// robust loss and solver settings as the free-facet fit (inverse/fit_problem.h); after it
// the facets of the FitParameters follow the cut, so simulation and matching run unchanged.

#include <Eigen/Core>
#include <set>
#include <vector>

#include "inverse/cut_model.h"
#include "inverse/fit_covariance.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"

namespace facetlab::inverse {

struct CutCovariance {
  bool valid = false;
  // The cut values' covariance, in their units squared; a value held at the CAD carries its
  // prior variance (and no correlation).
  Eigen::MatrixXd values;
  // The facets' and seats' covariance, propagated to first order through the planes
  // (finite differences of CutModel::planes): what the report's per-facet sigmas read.
  FitCovariance facets;

  double sigma(std::size_t value) const;
};

// Writes the planes of the cut values into the parameters' normals and distances.
void set_facets_from_cut(const CutModel& model, const std::vector<double>& cut_values,
                         FitParameters* parameters);

// Fits the cut values (`held` ones constant) and the seat poses from their current values;
// with a covariance, also the covariance at the solution.
SolveOutcome solve_cut(const ProblemSetup& setup, const CutModel& model,
                       const std::vector<MatchedTrace>& matched, const std::set<int>& held,
                       std::vector<double>* cut_values, FitParameters* parameters,
                       CutCovariance* covariance);

// The cut values whose posterior sigma exceeds determined_ratio x their prior sigma: held
// at the CAD in the final pass. An invalid covariance determines nothing.
std::set<int> undetermined_cut_values(const CutModel& model, const CutCovariance& covariance,
                                      const ReconstructOptions& options);

// The report's entries of the cut values: "cut.<name>" with the fitted value (not a
// deviation) in the name's unit, its sigma, prior sigma and whether the photos determine it;
// for the tier model "tier.<name>", a deviation from the CAD.
std::vector<FittedParameter> cut_value_parameters(const CutModel& model,
                                                  const std::vector<double>& values,
                                                  const CutCovariance& covariance,
                                                  const std::set<int>& held);

}  // namespace facetlab::inverse
