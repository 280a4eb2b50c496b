#pragma once

// The laser-direction nuisance of a photo (a fitted nuisance): the laser beam
// tilted by a small rotation about the point laser.through_in_rig, given as two angles
// (rad) about the two axes across the nominal beam that laser_tilt_axes names (rig x and
// y for a laser along -z). A turn about the beam's own axis is left out: a round beam of
// uniform irradiance looks the same turned, and what it would change (the polarisation's
// reference axis) no trace position sees.
//
// The fit keeps every predicted beam's start on the nominal (untilted) laser, and
// beam_pixel (inverse/trace_cost.h) tilts it by the photo's current tilt; so a prediction
// made on the tilted rig is handed to the fit with its starts untilted.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "forward/stone.h"
#include "inverse/beam_path.h"
#include "inverse/prediction.h"
#include "rig/rig.h"

namespace facetlab::inverse {

// The two tilt axes across the nominal laser direction: the rig x axis made perpendicular
// to it (the y axis when the laser runs nearly along x), and that axis crossed with the
// direction. For a laser along -z they are rig x and rig y.
std::array<Eigen::Vector3d, 2> laser_tilt_axes(const rig::Laser& laser);

// R(w) q - q for the rotation w (angle-axis, rad), by Rodrigues' formula written so that it
// is exactly zero when w is (a fit whose tilt stays zero gives bit-identical results to one
// without the tilt) and differentiable there (a Taylor series below 1e-6 rad, where its
// error is below 1e-19 of |q|).
template <typename T>
Vec3<T> rotation_change(const Vec3<T>& w, const Vec3<T>& q) {
  using std::sin;
  using std::sqrt;
  const Vec3<T> w_q = w.cross(q);
  const Vec3<T> w_w_q = w.cross(w_q);
  const T theta2 = w.squaredNorm();
  if (theta2 < 1e-12) return w_q + T(0.5) * w_w_q;
  const T theta = sqrt(theta2);
  const T half_sin = sin(T(0.5) * theta);
  // (1 - cos t) / t^2 as 2 sin^2(t/2) / t^2: no cancellation for small t.
  return (sin(theta) / theta) * w_q + (T(2.0) * half_sin * half_sin / theta2) * w_w_q;
}

// The rotation vector (rad) of a tilt.
template <typename T>
Vec3<T> laser_tilt_rotation(const rig::Laser& laser, const T* tilt_rad) {
  const std::array<Eigen::Vector3d, 2> axes = laser_tilt_axes(laser);
  return tilt_rad[0] * axes[0].cast<T>() + tilt_rad[1] * axes[1].cast<T>();
}

// The beam's central ray as it leaves the laser tilted by tilt_rad: its start on the
// nominal laser turned about the laser's pivot point.
template <typename T>
Ray<T> tilted_start(const rig::Laser& laser, const PredictedBeam& beam, const T* tilt_rad) {
  const Vec3<T> w = laser_tilt_rotation(laser, tilt_rad);
  const Vec3<T> start = beam.start_in_rig.cast<T>();
  const Vec3<T> direction = beam.start_direction_in_rig.cast<T>();
  const Vec3<T> from_pivot = start - laser.through_in_rig.cast<T>();
  return {start + rotation_change(w, from_pivot), direction + rotation_change(w, direction)};
}

// The rig with its laser tilted: direction and polarisation axis turned.
rig::Rig rig_with_laser_tilt(const rig::Rig& rig, const std::array<double, 2>& tilt_rad);

// predict_traces on the rig with its laser tilted, every beam's start then given on the
// nominal laser, as beam_pixel expects it.
std::vector<PredictedBeam> predict_traces_with_laser_tilt(const forward::Stone& stone,
                                                          const forward::StonePose& rig_from_stone,
                                                          const rig::Rig& nominal_rig,
                                                          const std::array<double, 2>& tilt_rad,
                                                          const PredictionOptions& options);

}  // namespace facetlab::inverse
