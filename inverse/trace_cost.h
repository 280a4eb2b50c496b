#pragma once

// The position residual of one matched trace, for Ceres: the central ray of the beam
// (inverse/prediction.h) followed along its fixed facet path with the fit's facets and seat
// pose, carried to the screen and through the camera, against the detected pixel, in units
// of the detection's sigma. Automatic differentiation runs through the same templated
// Snell's law, screen and camera maps the forward model uses.
//
// Parameter blocks, in order: for each distinct facet of the path (first appearance) its
// normal (3) and distance (1); then the photo's seat rotation (3) and offset (3) and laser
// tilt (2, inverse/laser_tilt.h); then the distance (1) of each facet of the beam's distance
// slopes that is not on the path.
//
// The correction (energy centroid - central ray) is frozen, except for its first-order
// change with facet distances when the beam carries distance slopes: a beam clipped by
// facet edges changes its cross-section, and so its centroid, as the facets move, by up to
// a few pixels per 10 um on a brilliant's slivers, while its central ray barely moves.

#include <ceres/dynamic_autodiff_cost_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "inverse/beam_path.h"
#include "inverse/laser_tilt.h"
#include "inverse/prediction.h"
#include "rig/rig.h"

namespace facetlab::inverse {

// The pixel where the beam's central ray lands, plus the beam's correction (its energy
// centroid's offset), for the photo's seat pose and laser tilt (the beam's start is on the
// nominal laser). plane_of_event(k) gives the plane, in the stone frame, of the facet the
// beam meets at its k-th event; the path must be well formed (well_formed_path). Each plane
// is carried to the rig frame as the ray reaches it, so nothing is allocated: this runs in
// every evaluation of every trace's cost.
template <typename T, typename PlaneOfEvent>
bool beam_pixel_along_path(const rig::Rig& rig, const Eigen::Matrix3d& base_rotation,
                           const PredictedBeam& beam, double n_stone,
                           const PlaneOfEvent& plane_of_event, const T* seat_aa,
                           const T* seat_offset, const T* laser_tilt_rad,
                           Eigen::Matrix<T, 2, 1>* pixel) {
  const Vec3<T> translation_mm = rig.stone_pose.rig_from_stone_translation_mm.cast<T>() +
                                 Vec3<T>(seat_offset[0], seat_offset[1], seat_offset[2]);
  const Mat3<T> rotation = rig_from_stone_rotation(base_rotation, seat_aa);
  const T n(n_stone);
  Ray<T> ray = tilted_start(rig.laser, beam, laser_tilt_rad);
  for (std::size_t k = 0; k < beam.path.size(); ++k) {
    // The first event meets the stone from outside.
    if (!cross_facet(plane_in_rig(plane_of_event(k), rotation, translation_mm), beam.events[k],
                     k > 0, n, &ray))
      return false;
  }
  Vec3<T> on_screen;
  if (!rig::screen_point_from_ray<T>(rig.screen, ray.origin_in_rig, ray.direction_in_rig,
                                     &on_screen))
    return false;
  if (!rig::pixel_from_screen_point<T>(rig, on_screen, pixel)) return false;
  (*pixel)[0] += beam.correction_px.x();
  (*pixel)[1] += beam.correction_px.y();
  return true;
}

// beam_pixel_along_path for facet planes in the stone frame indexed by facet (only the
// path's entries are read). False for a malformed path.
template <typename T>
bool beam_pixel(const rig::Rig& rig, const Eigen::Matrix3d& base_rotation,
                const PredictedBeam& beam, double n_stone,
                const std::vector<forward::Plane<T>>& planes_in_stone, const T* seat_aa,
                const T* seat_offset, const T* laser_tilt_rad, Eigen::Matrix<T, 2, 1>* pixel) {
  if (!well_formed_path(beam.path, beam.events, planes_in_stone.size())) return false;
  const auto plane_of_event = [&](std::size_t k) -> const forward::Plane<T>& {
    return planes_in_stone[beam.path[k]];
  };
  return beam_pixel_along_path(rig, base_rotation, beam, n_stone, plane_of_event, seat_aa,
                               seat_offset, laser_tilt_rad, pixel);
}

class TracePositionCost {
 public:
  TracePositionCost(const rig::Rig* rig, const Eigen::Matrix3d& base_rotation,
                    const PredictedBeam& beam, const Eigen::Vector2d& detected_px, double sigma_px,
                    double n_stone)
      : rig_(rig),
        base_rotation_(base_rotation),
        beam_(beam),
        detected_px_(detected_px),
        sigma_px_(sigma_px),
        n_stone_(n_stone) {
    if (!one_facet_per_event(beam.path, beam.events))
      throw std::invalid_argument(
          "TracePositionCost: a beam needs one event per facet of its path");
    for (int facet : beam.path) {
      auto known = std::find(facets_.begin(), facets_.end(), facet);
      if (known == facets_.end()) known = facets_.insert(facets_.end(), facet);
      event_block_.push_back(static_cast<int>(known - facets_.begin()));
    }
    for (const PredictedBeam::DistanceSlope& slope : beam.distance_slopes) {
      const auto on_path = std::find(facets_.begin(), facets_.end(), slope.facet);
      if (on_path != facets_.end()) {
        slope_block_.push_back(2 * static_cast<int>(on_path - facets_.begin()) + 1);
      } else {
        slope_block_.push_back(2 * static_cast<int>(facets_.size()) + 3 +
                               static_cast<int>(extra_facets_.size()));
        extra_facets_.push_back(slope.facet);
      }
    }
  }

  // The distinct facets of the path, in parameter-block order.
  const std::vector<int>& facets() const { return facets_; }
  // The facets whose distance moves the correction without being on the path, in
  // parameter-block order after the seat's and the laser's blocks.
  const std::vector<int>& extra_distance_facets() const { return extra_facets_; }
  const rig::Rig& rig() const { return *rig_; }
  const Eigen::Matrix3d& base_rotation() const { return base_rotation_; }
  const PredictedBeam& beam() const { return beam_; }
  const Eigen::Vector2d& detected_px() const { return detected_px_; }
  double sigma_px() const { return sigma_px_; }
  double n_stone() const { return n_stone_; }

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    using std::sqrt;
    const auto plane_of_event = [&](std::size_t event) {
      const int k = event_block_[event];
      const T* n = parameters[2 * k];
      const Vec3<T> normal_in_stone(n[0], n[1], n[2]);
      forward::Plane<T> plane;
      plane.normal = normal_in_stone / sqrt(normal_in_stone.squaredNorm());
      plane.distance_mm = parameters[2 * k + 1][0];
      return plane;
    };
    Eigen::Matrix<T, 2, 1> pixel;
    const std::size_t seat_block = 2 * facets_.size();
    if (!beam_pixel_along_path(*rig_, base_rotation_, beam_, n_stone_, plane_of_event,
                               parameters[seat_block], parameters[seat_block + 1],
                               parameters[seat_block + 2], &pixel))
      return false;
    for (std::size_t k = 0; k < slope_block_.size(); ++k) {
      const PredictedBeam::DistanceSlope& slope = beam_.distance_slopes[k];
      const T moved_mm = parameters[slope_block_[k]][0] - slope.distance_mm;
      pixel[0] += moved_mm * slope.correction_px_per_mm.x();
      pixel[1] += moved_mm * slope.correction_px_per_mm.y();
    }
    residuals[0] = (pixel[0] - detected_px_.x()) / sigma_px_;
    residuals[1] = (pixel[1] - detected_px_.y()) / sigma_px_;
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
    function->AddParameterBlock(2);
    for (std::size_t k = 0; k < cost.extra_facets_.size(); ++k) function->AddParameterBlock(1);
    function->SetNumResiduals(2);
    return function;
  }

 private:
  const rig::Rig* rig_;
  Eigen::Matrix3d base_rotation_;
  PredictedBeam beam_;
  Eigen::Vector2d detected_px_;
  double sigma_px_;
  double n_stone_;
  std::vector<int> facets_;
  std::vector<int> event_block_;  // per event of the path, the index of its facet in facets_
  std::vector<int> extra_facets_;
  std::vector<int> slope_block_;  // per distance slope, the index of its distance block
};

// The position residual of a trace for facet planes a tied model (the cut, tiers) has
// computed, indexed by facet: every facet of the path and of the beam's distance slopes
// must be there. The slopes move the correction by the planes' distances.
template <typename T>
bool tied_model_residual(const TracePositionCost& position,
                         const std::vector<forward::Plane<T>>& planes, const T* seat_aa,
                         const T* seat_offset, const T* laser_tilt_rad, T* residuals) {
  const PredictedBeam& beam = position.beam();
  Eigen::Matrix<T, 2, 1> pixel;
  if (!beam_pixel(position.rig(), position.base_rotation(), beam, position.n_stone(), planes,
                  seat_aa, seat_offset, laser_tilt_rad, &pixel))
    return false;
  for (const PredictedBeam::DistanceSlope& slope : beam.distance_slopes) {
    const T moved_mm = planes[slope.facet].distance_mm - slope.distance_mm;
    pixel[0] += moved_mm * slope.correction_px_per_mm.x();
    pixel[1] += moved_mm * slope.correction_px_per_mm.y();
  }
  residuals[0] = (pixel[0] - position.detected_px().x()) / position.sigma_px();
  residuals[1] = (pixel[1] - position.detected_px().y()) / position.sigma_px();
  return true;
}

// The Ceres cost of a tied model's functor (owned): `values` blocks of one value, then the
// photo's seat rotation (3), offset (3) and laser tilt (2).
template <typename Cost>
ceres::CostFunction* tied_model_cost_function(Cost* functor, std::size_t values) {
  auto* function = new ceres::DynamicAutoDiffCostFunction<Cost, 4>(functor);
  for (std::size_t k = 0; k < values; ++k) function->AddParameterBlock(1);
  function->AddParameterBlock(3);
  function->AddParameterBlock(3);
  function->AddParameterBlock(2);
  function->SetNumResiduals(2);
  return function;
}

// The flux residual of one matched trace: log10 of the detected flux against the
// prediction's, moved to first order by the facet distances (the beam's distance slopes:
// beam areas are what distances change), in units of sigma_decades. The normals' effect
// on fluxes is left out: positions fix the normals to ~0.01 deg, which changes a flux by
// well under a per cent. Blocks: the distance (1) of each facet of the slopes, in order.
class TraceFluxCost {
 public:
  TraceFluxCost(const PredictedBeam& beam, double log10_detected_minus_scale, double sigma_decades)
      : beam_(beam), log10_observed_(log10_detected_minus_scale), sigma_decades_(sigma_decades) {}

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    T log10_predicted = T(std::log10(beam_.flux_w));
    for (std::size_t k = 0; k < beam_.distance_slopes.size(); ++k) {
      const PredictedBeam::DistanceSlope& slope = beam_.distance_slopes[k];
      log10_predicted += (parameters[k][0] - slope.distance_mm) * slope.log10_flux_per_mm;
    }
    residuals[0] = (T(log10_observed_) - log10_predicted) / sigma_decades_;
    return true;
  }

  static ceres::CostFunction* Create(const TraceFluxCost& cost) {
    auto* function =
        new ceres::DynamicAutoDiffCostFunction<TraceFluxCost, 4>(new TraceFluxCost(cost));
    for (std::size_t k = 0; k < cost.beam_.distance_slopes.size(); ++k)
      function->AddParameterBlock(1);
    function->SetNumResiduals(1);
    return function;
  }

 private:
  PredictedBeam beam_;
  double log10_observed_;
  double sigma_decades_;
};

}  // namespace facetlab::inverse
