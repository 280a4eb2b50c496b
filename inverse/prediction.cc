#include "inverse/prediction.h"

#include <algorithm>
#include <array>
#include <optional>

#include "forward/tracer.h"
#include "inverse/beam_path.h"
#include "rig/protrusion_angles.h"

namespace facetlab::inverse {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// The tracer's exit centroid lies on the beam's central line but not necessarily on the
// exit facet; starting this far out along the beam puts the backward ray surely outside.
constexpr double kBackOffMm = 100.0;

// The energy centroid in the image of a beam of uniform irradiance over its exit
// cross-section: area-weighted mean of the projected cell centroids. nullopt when a cell
// does not reach the screen or the camera.
std::optional<Vector2d> image_energy_centroid(const rig::Rig& rig,
                                              const std::vector<Vector3d>& cross_section_in_rig,
                                              const Vector3d& direction_in_rig, int subdivisions) {
  if (cross_section_in_rig.size() < 3) return std::nullopt;
  const int n = std::max(1, subdivisions);
  Vector2d weighted = Vector2d::Zero();
  double total_area = 0.0;
  const Vector3d& a = cross_section_in_rig[0];
  for (std::size_t k = 1; k + 1 < cross_section_in_rig.size(); ++k) {
    const Vector3d& b = cross_section_in_rig[k];
    const Vector3d& c = cross_section_in_rig[k + 1];
    const Vector3d eu = (b - a) / n;
    const Vector3d ev = (c - a) / n;
    const double cell_area = 0.5 * eu.cross(ev).norm();
    if (!(cell_area > 0)) continue;
    // Barycentric grid: upright cells (i, j) and inverted ones, each of the same area.
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        std::array<Vector3d, 2> centroids = {a + (i + 1.0 / 3.0) * eu + (j + 1.0 / 3.0) * ev,
                                             a + (i + 2.0 / 3.0) * eu + (j + 2.0 / 3.0) * ev};
        const int cells = (i + j + 1 < n) ? 2 : 1;
        for (int m = 0; m < cells; ++m) {
          Vector3d on_screen;
          if (!rig::screen_point_from_ray<double>(rig.screen, centroids[m], direction_in_rig,
                                                  &on_screen))
            return std::nullopt;
          const auto pixel = rig::pixel_from_screen_point(rig, on_screen);
          if (!pixel) return std::nullopt;
          weighted += cell_area * *pixel;
          total_area += cell_area;
        }
      }
    }
  }
  if (!(total_area > 0)) return std::nullopt;
  return weighted / total_area;
}

// The stone's facet planes carried into the rig frame by the pose (plane_in_rig).
std::vector<forward::Plane<double>> planes_in_rig(const forward::Stone& stone,
                                                  const forward::StonePose& pose) {
  std::vector<forward::Plane<double>> planes;
  planes.reserve(stone.facets.size());
  for (const forward::Plane<double>& plane : stone_planes(stone))
    planes.push_back(
        plane_in_rig(plane, pose.rig_from_stone_rotation, pose.rig_from_stone_translation_mm));
  return planes;
}

// Whether any edge of the stone is rounded (a radius > 0 for all or for some edges).
bool has_rounded_edges(const forward::Stone& stone) {
  if (!stone.edges) return false;
  if (stone.edges->rounding_radius_mm > 0) return true;
  for (const auto& edge : stone.edges->overrides)
    if (edge.profile.radius_mm > 0 || !edge.profile.curvature_per_mm.empty()) return true;
  return false;
}

}  // namespace

std::vector<PredictedBeam> predict_traces(const forward::Stone& stone,
                                          const forward::StonePose& rig_from_stone,
                                          const rig::Rig& rig, const PredictionOptions& options) {
  forward::Scene scene = rig::scene_for_rig(rig);
  scene.stone_pose = rig_from_stone;
  scene.limits = options.limits;
  scene.model.polarisation = true;
  if (options.protrusions && has_rounded_edges(stone))
    scene.model.edges = forward::EdgeModel::kAnalytic;
  const forward::TraceResult result = forward::trace_scene(stone, scene);
  const std::vector<forward::Plane<double>> planes = planes_in_rig(stone, rig_from_stone);
  const double n_stone = stone.material.refractive_index.at(rig.laser.wavelength_nm);
  const Vector3d laser_direction = rig.laser.direction_in_rig.normalized();

  std::vector<PredictedBeam> beams;
  for (std::size_t i = 0; i < result.exit_beams.size(); ++i) {
    const forward::ExitBeam& exit = result.exit_beams[i];
    if (!exit.screen || !(exit.flux_w > 0)) continue;
    const auto pixel = image_energy_centroid(rig, exit.cross_section_in_rig, exit.direction_in_rig,
                                             options.subdivisions);
    if (!pixel) continue;
    const double m = options.edge_margin_px;
    if (pixel->x() < m || pixel->y() < m || pixel->x() > rig.camera.width_px - 1 - m ||
        pixel->y() > rig.camera.height_px - 1 - m)
      continue;
    Ray<double> back;
    if (!follow_path_backwards(planes, exit.path, exit.events, n_stone, exit.centroid_in_rig,
                               exit.direction_in_rig, kBackOffMm, &back))
      continue;
    PredictedBeam beam;
    beam.exit_beam = static_cast<int>(i);
    beam.path = exit.path;
    beam.events = exit.events;
    beam.flux_w = exit.flux_w;
    beam.start_direction_in_rig = laser_direction;
    // Start well outside the stone, on the same input ray.
    beam.start_in_rig = back.origin_in_rig - 20.0 * laser_direction;
    Ray<double> central{beam.start_in_rig, laser_direction};
    Vector3d on_screen;
    if (!follow_path(planes, beam.path, beam.events, n_stone, &central) ||
        !rig::screen_point_from_ray<double>(rig.screen, central.origin_in_rig,
                                            central.direction_in_rig, &on_screen))
      continue;
    const auto central_pixel = rig::pixel_from_screen_point(rig, on_screen);
    if (!central_pixel) continue;
    beam.pixel = *pixel;
    beam.correction_px = *pixel - *central_pixel;
    beam.protrusion_angles_rad = rig::protrusion_image_angles_rad(rig, exit);
    beams.push_back(std::move(beam));
  }
  std::sort(beams.begin(), beams.end(),
            [](const PredictedBeam& a, const PredictedBeam& b) { return a.flux_w > b.flux_w; });
  if (!beams.empty()) {
    const double threshold_w = options.min_flux_rel * beams.front().flux_w;
    beams.erase(std::remove_if(beams.begin(), beams.end(),
                               [&](const PredictedBeam& b) { return b.flux_w < threshold_w; }),
                beams.end());
  }
  return beams;
}

std::string path_names(const forward::Stone& stone, const std::vector<int>& path) {
  std::string names;
  for (int facet : path) {
    if (!names.empty()) names += ' ';
    names += (facet >= 0 && facet < static_cast<int>(stone.facets.size()))
                 ? stone.facets[facet].name
                 : std::string("?");
  }
  return names;
}

}  // namespace facetlab::inverse
