#pragma once

// The position residual of one matched trace, for Ceres: the central ray of the beam
// (inverse/prediction.h) followed along its fixed facet path with the fit's facets and seat
// pose, carried to the screen and through the camera, against the detected pixel, in units
// of the detection's sigma. Automatic differentiation runs through the same templated
// Snell's law, screen and camera maps the forward model uses.
//
// Parameter blocks, in order: for each distinct facet of the path (first appearance) its
// normal (3) and distance (1); then the photo's seat rotation (3) and offset (3).

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "calib/rig.h"
#include "inverse/beam_path.h"
#include "inverse/prediction.h"

namespace facetlab::inverse {

class TracePositionCost {
 public:
  TracePositionCost(const calib::Rig* rig, const Eigen::Matrix3d& base_rotation,
                    const PredictedBeam& beam, const Eigen::Vector2d& detected_px, double sigma_px,
                    double n_stone)
      : rig_(rig),
        base_rotation_(base_rotation),
        beam_(beam),
        detected_px_(detected_px),
        sigma_px_(sigma_px),
        n_stone_(n_stone) {
    for (int facet : beam.path) {
      if (std::find(facets_.begin(), facets_.end(), facet) == facets_.end())
        facets_.push_back(facet);
    }
    max_facet_ = *std::max_element(facets_.begin(), facets_.end());
  }

  // The distinct facets of the path, in parameter-block order.
  const std::vector<int>& facets() const { return facets_; }

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    using std::sqrt;
    const T* seat_aa = parameters[2 * facets_.size()];
    const T* seat_offset = parameters[2 * facets_.size() + 1];
    const Vec3<T> translation_mm = rig_->stone_pose.rig_from_stone_translation_mm.cast<T>() +
                                   Vec3<T>(seat_offset[0], seat_offset[1], seat_offset[2]);
    std::vector<forward::Plane<T>> planes(max_facet_ + 1);
    for (std::size_t k = 0; k < facets_.size(); ++k) {
      const T* n = parameters[2 * k];
      Vec3<T> normal_in_stone(n[0], n[1], n[2]);
      normal_in_stone /= sqrt(normal_in_stone.squaredNorm());
      forward::Plane<T> seated;
      seated.normal = base_rotation_.cast<T>() * normal_in_stone;
      seated.distance_mm = parameters[2 * k + 1][0];
      planes[facets_[k]] = plane_in_rig(seated, seat_aa, translation_mm);
    }
    Ray<T> ray{beam_.start_in_rig.cast<T>(), beam_.start_direction_in_rig.cast<T>()};
    if (!follow_path(planes, beam_.path, beam_.events, T(n_stone_), &ray)) return false;
    Vec3<T> on_screen;
    if (!calib::screen_point_from_ray<T>(rig_->screen, ray.origin_in_rig, ray.direction_in_rig,
                                         &on_screen))
      return false;
    Eigen::Matrix<T, 2, 1> pixel;
    if (!calib::pixel_from_screen_point<T>(*rig_, on_screen, &pixel)) return false;
    residuals[0] = (pixel[0] + beam_.correction_px.x() - detected_px_.x()) / sigma_px_;
    residuals[1] = (pixel[1] + beam_.correction_px.y() - detected_px_.y()) / sigma_px_;
    return true;
  }

  // A Ceres cost function owning a copy of the functor; facets() of the returned functor
  // says which blocks to pass.
  static ceres::CostFunction* Create(const TracePositionCost& cost) {
    auto* function =
        new ceres::DynamicAutoDiffCostFunction<TracePositionCost, 4>(new TracePositionCost(cost));
    for (std::size_t k = 0; k < cost.facets_.size(); ++k) {
      function->AddParameterBlock(3);
      function->AddParameterBlock(1);
    }
    function->AddParameterBlock(3);
    function->AddParameterBlock(3);
    function->SetNumResiduals(2);
    return function;
  }

 private:
  const calib::Rig* rig_;
  Eigen::Matrix3d base_rotation_;
  PredictedBeam beam_;
  Eigen::Vector2d detected_px_;
  double sigma_px_;
  double n_stone_;
  std::vector<int> facets_;
  int max_facet_ = 0;
};

}  // namespace facetlab::inverse
