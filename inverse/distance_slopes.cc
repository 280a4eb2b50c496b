#include "inverse/distance_slopes.h"

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "inverse/laser_tilt.h"
#include "inverse/trace_cost.h"

namespace facetlab::inverse {
namespace {

using PathKey = std::pair<std::vector<int>, std::string>;

// Path -> index of the one beam with it; -1 for a path two beams share.
std::map<PathKey, int> unique_paths(const std::vector<PredictedBeam>& beams) {
  std::map<PathKey, int> index;
  for (std::size_t i = 0; i < beams.size(); ++i) {
    const auto [it, inserted] =
        index.insert({{beams[i].path, beams[i].events}, static_cast<int>(i)});
    if (!inserted) it->second = -1;
  }
  return index;
}

}  // namespace

void add_distance_slopes(const forward::Stone& cad, const FitParameters& parameters,
                         const PhotoObservation& photo, int photo_index,
                         const PredictionOptions& options, double step_mm,
                         std::vector<PredictedBeam>* beams) {
  const SeatPose& seat = parameters.seats[photo_index];
  const std::array<double, 2>& laser_tilt_rad = parameters.laser_tilts_rad[photo_index];
  const forward::StonePose pose = photo_pose(photo.rig, photo.turn_deg, seat);
  const Eigen::Matrix3d base_rotation = seat_base_rotation(photo.rig, photo.turn_deg);
  const double n_stone = cad.material.refractive_index.at(photo.rig.laser.wavelength_nm);
  const std::map<PathKey, int> base_paths = unique_paths(*beams);
  for (PredictedBeam& beam : *beams) beam.distance_slopes.clear();
  // The moved stones' beams give pixels and fluxes only: their protrusions are not needed.
  PredictionOptions moved_options = options;
  moved_options.protrusions = false;

  for (std::size_t facet = 0; facet < cad.facets.size(); ++facet) {
    FitParameters moved = parameters;
    moved.distances_mm[facet] += step_mm;
    const std::vector<PredictedBeam> moved_beams = predict_traces_with_laser_tilt(
        stone_from_parameters(cad, moved), pose, photo.rig, laser_tilt_rad, moved_options);
    const std::vector<forward::Plane<double>> moved_planes = planes_in_stone(moved);
    for (const auto& [key, moved_index] : unique_paths(moved_beams)) {
      const auto base = base_paths.find(key);
      if (moved_index < 0 || base == base_paths.end() || base->second < 0) continue;
      PredictedBeam& beam = (*beams)[base->second];
      const PredictedBeam& moved_beam = moved_beams[moved_index];
      // Where the fit's model (central ray + frozen correction) puts the beam after the
      // move; the rest of the centroid's move is the correction's.
      Eigen::Vector2d model_px;
      if (!beam_pixel(photo.rig, base_rotation, beam, n_stone, moved_planes,
                      seat.rotation_aa.data(), seat.offset_mm.data(), laser_tilt_rad.data(),
                      &model_px))
        continue;
      PredictedBeam::DistanceSlope slope;
      slope.facet = static_cast<int>(facet);
      slope.distance_mm = parameters.distances_mm[facet];
      slope.correction_px_per_mm = (moved_beam.pixel - model_px) / step_mm;
      if (beam.flux_w > 0 && moved_beam.flux_w > 0)
        slope.log10_flux_per_mm = std::log10(moved_beam.flux_w / beam.flux_w) / step_mm;
      // Facets that neither clip nor shade the beam change nothing (to rounding).
      const bool moves_centroid = slope.correction_px_per_mm.norm() * step_mm > 1e-6;
      const bool moves_flux = std::abs(slope.log10_flux_per_mm) * step_mm > 1e-9;
      if (moves_centroid || moves_flux) beam.distance_slopes.push_back(slope);
    }
  }
}

}  // namespace facetlab::inverse
