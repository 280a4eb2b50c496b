#include "inverse/fit_json.h"

#include <cmath>

#include "forward/stone_json.h"
#include "util/json_access.h"

namespace facetlab::inverse {
namespace {

using nlohmann::json;

json pixel_json(const Eigen::Vector2d& pixel) {
  return json::array({number_or_null(pixel.x()), number_or_null(pixel.y())});
}

json pixels_json(const std::vector<Eigen::Vector2d>& pixels) {
  json list = json::array();
  for (const Eigen::Vector2d& pixel : pixels) list.push_back(pixel_json(pixel));
  return list;
}

json parameter_json(const FittedParameter& parameter) {
  return {{"name", parameter.name},
          {"value", number_or_null(parameter.value)},
          {"sigma", number_or_null(parameter.sigma)},
          {"prior_sigma", number_or_null(parameter.prior_sigma)},
          {"determined", parameter.determined}};
}

json deviation_json(const FacetDeviation& deviation) {
  return {{"name", deviation.name},
          {"normal_deg", number_or_null(deviation.normal_deg)},
          {"normal_sigma_deg", number_or_null(deviation.normal_sigma_deg)},
          {"distance_mm", number_or_null(deviation.distance_mm)},
          {"distance_sigma_mm", number_or_null(deviation.distance_sigma_mm)},
          {"matched_traces", deviation.matched_traces}};
}

// Rows of R, as a scene's stone_pose writes them (x_in_rig = R x_in_stone + t).
json pose_json(const forward::StonePose& pose) {
  const Eigen::Matrix3d& r = pose.rig_from_stone_rotation;
  json rows = json::array();
  for (int i = 0; i < 3; ++i) {
    rows.push_back({number_or_null(r(i, 0)), number_or_null(r(i, 1)), number_or_null(r(i, 2))});
  }
  const Eigen::Vector3d& t = pose.rig_from_stone_translation_mm;
  return {
      {"R", rows},
      {"t", json::array({number_or_null(t.x()), number_or_null(t.y()), number_or_null(t.z())})}};
}

json residual_json(const TraceResidual& residual) {
  return {{"photo", residual.photo},
          {"detected_px", pixel_json(residual.detected_px)},
          {"predicted_px", pixel_json(residual.predicted_px)},
          {"path", residual.path},
          {"events", residual.events},
          {"protrusions_predicted_deg", residual.protrusions_predicted_deg},
          {"protrusions_detected_deg", residual.protrusions_detected_deg}};
}

json chi_square_json(const ChiSquareCheck& check) {
  return {{"chi2", number_or_null(check.chi2)},
          {"residuals", check.residuals},
          {"free_parameters", check.free_parameters},
          {"dof", check.dof},
          {"p_value", number_or_null(check.p_value)},
          {"passed", check.passed},
          {"sigma_scale", number_or_null(check.sigma_scale)}};
}

json consistency_json(const GroupConsistency& group) {
  return {{"name", group.name},
          {"traces", group.traces},
          {"chi2", number_or_null(group.chi2)},
          {"dof", group.dof},
          {"p_value", number_or_null(group.p_value)},
          {"consistent", group.consistent}};
}

json photo_json(const PhotoTraces& photo) {
  return {{"image_size", json::array({photo.image_width_px, photo.image_height_px})},
          {"detected_px", pixels_json(photo.detected_px)},
          {"predicted_cad_px", pixels_json(photo.predicted_cad_px)},
          {"predicted_fitted_px", pixels_json(photo.predicted_fitted_px)}};
}

// The settings the fit ran with, so a result can be reproduced and compared.
json options_json(const ReconstructOptions& options) {
  const PriorSigmas& prior = options.prior;
  const forward::TraceLimits& limits = options.trace_limits;
  return {{"model", stone_model_name(options.model)},
          {"prior",
           {{"facet_normal_deg", prior.facet_normal_deg},
            {"facet_distance_mm", prior.facet_distance_mm},
            {"seat_tilt_deg", prior.seat_tilt_deg},
            {"seat_offset_mm", prior.seat_offset_mm},
            {"laser_tilt_deg", prior.laser_tilt_deg}}},
          {"trace_limits",
           {{"max_depth", limits.max_depth},
            {"min_flux_rel", limits.min_flux_rel},
            {"min_flux_w", limits.min_flux_w},
            {"max_beams", limits.max_beams}}},
          {"min_predicted_flux_rel", options.min_predicted_flux_rel},
          {"gate_schedule_px", options.gate_schedule_px},
          {"depth_schedule", options.depth_schedule},
          {"count_schedule", options.count_schedule},
          {"passes_per_round", options.passes_per_round},
          {"match_flux_weight", options.match_flux_weight},
          {"flux_distance_sigma_mm", options.flux_distance_sigma_mm},
          {"first_round_variants", options.first_round_variants},
          {"coarse_passes", options.coarse_passes},
          {"max_rounds", options.max_rounds},
          {"huber_scale_sigmas", options.huber_scale_sigmas},
          {"early_loss_fraction", options.early_loss_fraction},
          {"min_sigma_px", options.min_sigma_px},
          {"fit_distances", options.fit_distances},
          {"flux_sigma_decades", options.flux_sigma_decades},
          {"determined_ratio", options.determined_ratio},
          {"inflate_sigmas", options.inflate_sigmas},
          {"max_solver_iterations", options.max_solver_iterations},
          {"function_tolerance", options.function_tolerance},
          {"parameter_tolerance", options.parameter_tolerance}};
}

template <typename Item, typename ToJson>
json list_json(const std::vector<Item>& items, ToJson to_json_item) {
  json list = json::array();
  for (const Item& item : items) list.push_back(to_json_item(item));
  return list;
}

}  // namespace

json fit_section_json(const ReconstructResult& result, const ReconstructOptions& options) {
  json fit;
  fit["status"] = result.status;
  fit["status_reasons"] = result.status_reasons;
  fit["model"] = stone_model_name(options.model);
  fit["rms_px"] = number_or_null(result.rms_px);
  fit["rms_cad_px"] = number_or_null(result.rms_cad_px);
  fit["matched"] = result.matched;
  fit["unmatched_predicted"] = result.unmatched_predicted;
  fit["unmatched_detected"] = result.unmatched_detected;
  fit["rounds"] = result.rounds;
  fit["solver_iterations"] = result.solver_iterations;
  fit["time_s"] = number_or_null(result.time_s);
  fit["chi_square"] = chi_square_json(result.chi_square);
  fit["consistency"] = {{"facets", list_json(result.facet_consistency, consistency_json)},
                        {"photos", list_json(result.photo_consistency, consistency_json)}};
  fit["parameters"] = list_json(result.parameters, parameter_json);
  fit["deviations"] = list_json(result.deviations, deviation_json);
  fit["poses"] = list_json(result.fitted_pose, pose_json);
  fit["residuals"] = list_json(result.residuals, residual_json);
  fit["photos"] = list_json(result.photos, photo_json);
  fit["options"] = options_json(options);
  fit["log"] = result.log;
  return fit;
}

json fitted_stone_json(const ReconstructResult& result, const ReconstructOptions& options) {
  json document = forward::stone_to_json(result.fitted);
  document["fit"] = fit_section_json(result, options);
  return document;
}

}  // namespace facetlab::inverse
