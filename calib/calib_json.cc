#include "calib/calib_json.h"

#include <cmath>

#include "rig/rig_json.h"
#include "util/json_access.h"

namespace facetlab::calib {
namespace {

using nlohmann::json;

json pixel_json(const Eigen::Vector2d& p) {
  return json::array({p.x(), p.y()});
}

std::vector<std::string> parameter_names(int coefficients) {
  static const char* names[] = {"k1", "k2", "p1", "p2", "k3", "k4",
                                "k5", "k6", "s1", "s2", "s3", "s4"};
  std::vector<std::string> out = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < coefficients && i < 12; ++i) out.push_back(names[i]);
  return out;
}

json views_json(const std::vector<ViewReport>& views) {
  json out = json::array();
  for (const ViewReport& v : views) {
    out.push_back(
        {{"image", v.name},
         {"corners", v.corners},
         {"rms_px", v.rms_px},
         {"worst_px", v.worst_px},
         {"camera_from_board",
          {{"angle_axis", to_json(v.pose.angle_axis)}, {"t", to_json(v.pose.translation_mm)}}}});
  }
  return out;
}

json rejected_json(const std::vector<RejectedView>& rejected) {
  json out = json::array();
  for (const RejectedView& r : rejected) out.push_back({{"image", r.name}, {"reason", r.reason}});
  return out;
}

json calibration_block(const IntrinsicsResult& r) {
  const int n = static_cast<int>(r.intrinsics.size());
  const bool has_covariance = r.covariance.rows() == n;
  auto sigma = [&](int i) {
    return has_covariance ? number_or_null(std::sqrt(r.covariance(i, i))) : json(nullptr);
  };
  json distortion_sigma = json::array();
  for (int i = 4; i < n; ++i) distortion_sigma.push_back(sigma(i));
  json covariance = json::array();
  if (has_covariance) {
    for (int i = 0; i < n; ++i) {
      json row = json::array();
      for (int j = 0; j < n; ++j) row.push_back(number_or_null(r.covariance(i, j)));
      covariance.push_back(row);
    }
  }
  return {{"coefficients", n - 4},
          {"rms_px", r.rms_px},
          {"residual_sigma_px", r.residual_sigma_px},
          {"corners", r.corners},
          {"parameters", parameter_names(n - 4)},
          {"sigma",
           {{"fx", sigma(0)},
            {"fy", sigma(1)},
            {"cx", sigma(2)},
            {"cy", sigma(3)},
            {"distortion", distortion_sigma}}},
          {"covariance", covariance},
          {"views", views_json(r.views)},
          {"rejected", rejected_json(r.rejected)}};
}

}  // namespace

json intrinsics_to_json(const IntrinsicsResult& result, const BoardSpec& spec) {
  json document = rig::camera_only_rig_json(result.camera);
  json block = calibration_block(result);
  block["board"] = render::board_spec_text(spec);
  json scores = json::array();
  for (const ModelScore& s : result.model_scores) {
    scores.push_back({{"coefficients", s.coefficients},
                      {"training_rms_px", s.training_rms_px},
                      {"heldout_rms_px", number_or_null(s.heldout_rms_px)}});
  }
  block["model_selection"] = {
      {"candidates", scores},
      {"chosen", result.intrinsics.size() - 4},
      {"rule",
       "held-out views (cross-validation): 8 coefficients only if their held-out RMS is "
       "lower by more than 2 %"}};
  block["notes"] = result.notes;
  document["calibration"] = block;
  return document;
}

json screen_pose_to_json(const ScreenPoseResult& r, const BoardSpec& spec,
                         const render::BoardPlacement& placement) {
  json map = json::array();
  double worst = 0;
  for (size_t i = 0; i < r.map_pixels.size(); ++i) {
    map.push_back(
        {{"pixel", pixel_json(r.map_pixels[i])}, {"sigma_deg", r.map_direction_sigma_deg[i]}});
    worst = std::max(worst, r.map_direction_sigma_deg[i]);
  }
  return {{"board", render::board_spec_text(spec)},
          {"placement", render::placement_to_json(placement)},
          {"corners", r.corners},
          {"rms_px", r.rms_px},
          {"worst_px", r.worst_px},
          {"corner_listing", r.ordering},
          {"camera_rotation_sigma_deg", r.camera_rotation_sigma_deg},
          {"camera_centre_sigma_mm", r.camera_centre_sigma_mm},
          {"direction_sigma_deg", {{"max", worst}, {"map", map}}}};
}

json check_to_json(const CheckResult& r, const BoardSpec& spec) {
  json grid = json::array();
  for (size_t i = 0; i < r.grid_pixels.size(); ++i) {
    grid.push_back({{"pixel", pixel_json(r.grid_pixels[i])},
                    {"difference_px", r.grid_difference_px[i]},
                    {"sigma_sum_px", r.grid_sigma_sum_px[i]}});
  }
  auto half = [](const IntrinsicsResult& h) {
    json b = calibration_block(h);
    b["camera"] = rig::camera_to_json(h.camera);
    return b;
  };
  return {
      {"format", "facetlab.calibration_check/1"},
      {"board", render::board_spec_text(spec)},
      {"pass", r.pass},
      {"failures", r.failures},
      {"coefficients", r.coefficients},
      {"agreement",
       {{"pass", r.agreement_pass},
        {"max_ratio", number_or_null(r.max_agreement_ratio)},
        {"limit", 1.5},
        {"worst_pixel", pixel_json(r.worst_pixel)},
        {"max_difference_px", r.max_difference_px},
        {"grid", grid}}},
      {"outliers", {{"pass", r.outliers_pass}, {"fraction", r.outlier_fraction}, {"limit", 0.03}}},
      {"noise",
       {{"pass", r.noise_pass},
        {"residual_sigma_px", r.residual_sigma_px},
        {"corner_noise_px", number_or_null(r.corner_noise_px)}}},
      {"full", half(r.full)},
      {"halves", json::array({half(r.half_a), half(r.half_b)})}};
}

}  // namespace facetlab::calib
