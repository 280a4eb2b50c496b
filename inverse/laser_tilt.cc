#include "inverse/laser_tilt.h"

namespace facetlab::inverse {

std::array<Eigen::Vector3d, 2> laser_tilt_axes(const rig::Laser& laser) {
  const Eigen::Vector3d d = laser.direction_in_rig.normalized();
  Eigen::Vector3d first = Eigen::Vector3d::UnitX() - d.x() * d;
  // |d.x| > 0.87: x is too close to the beam to give a well-conditioned axis.
  if (first.norm() < 0.5) first = Eigen::Vector3d::UnitY() - d.y() * d;
  first.normalize();
  return {first, first.cross(d)};
}

rig::Rig rig_with_laser_tilt(const rig::Rig& rig, const std::array<double, 2>& tilt_rad) {
  rig::Rig tilted = rig;
  const Eigen::Vector3d w = laser_tilt_rotation(rig.laser, tilt_rad.data());
  tilted.laser.direction_in_rig += rotation_change(w, rig.laser.direction_in_rig);
  if (rig.laser.s_axis_in_rig)
    *tilted.laser.s_axis_in_rig += rotation_change(w, *rig.laser.s_axis_in_rig);
  return tilted;
}

std::vector<PredictedBeam> predict_traces_with_laser_tilt(const forward::Stone& stone,
                                                          const forward::StonePose& rig_from_stone,
                                                          const rig::Rig& nominal_rig,
                                                          const std::array<double, 2>& tilt_rad,
                                                          const PredictionOptions& options) {
  std::vector<PredictedBeam> beams =
      predict_traces(stone, rig_from_stone, rig_with_laser_tilt(nominal_rig, tilt_rad), options);
  const std::array<double, 2> back = {-tilt_rad[0], -tilt_rad[1]};
  const Eigen::Vector3d nominal_direction = nominal_rig.laser.direction_in_rig.normalized();
  for (PredictedBeam& beam : beams) {
    // Turning back by -w undoes the tilt to rounding (the axes are the nominal laser's).
    beam.start_in_rig = tilted_start(nominal_rig.laser, beam, back.data()).origin_in_rig;
    beam.start_direction_in_rig = nominal_direction;
  }
  return beams;
}

}  // namespace facetlab::inverse
