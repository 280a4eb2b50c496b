#pragma once

// The position residual of one matched trace with the cut model (inverse/cut_model.h): the
// facets of the beam's path are the cut's planes for the fitted cut values, and the rest is
// TracePositionCost's (inverse/trace_cost.h): the central ray along the fixed path, the
// screen, the camera, the frozen correction moved to first order by the distance slopes,
// here the distances the cut values give. Blocks: one per cut value (1), in the model's
// order; then the photo's seat rotation (3), offset (3) and laser tilt (2).

#include <ceres/dynamic_autodiff_cost_function.h>

#include <vector>

#include "inverse/cut_model.h"
#include "inverse/trace_cost.h"

namespace facetlab::inverse {

class CutPositionCost {
 public:
  CutPositionCost(const TracePositionCost& position, const CutModel* model)
      : position_(position), model_(model) {}

  const TracePositionCost& position() const { return position_; }

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const std::size_t n = model_->names.size();
    return tied_model_residual(position_, model_->planes(parameters), parameters[n],
                               parameters[n + 1], parameters[n + 2], residuals);
  }

  static ceres::CostFunction* Create(const CutPositionCost& cost) {
    return tied_model_cost_function(new CutPositionCost(cost), cost.model_->names.size());
  }

 private:
  TracePositionCost position_;
  const CutModel* model_;
};

}  // namespace facetlab::inverse
