#include "render/render_truth.h"

#include "forward/scene_json.h"
#include "rig/protrusion_angles.h"
#include "rig/rig_json.h"
#include "util/math.h"

namespace facetlab::render {

using rig::rig_to_json;
namespace {

nlohmann::json vector_json(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json trace_json(const RenderedTrace& trace, const forward::ExitBeam& beam,
                          const std::vector<std::string>& facet_names, const rig::Rig& rig) {
  nlohmann::json protrusions = nlohmann::json::array();
  for (double angle : rig::protrusion_image_angles_rad(rig, beam))
    protrusions.push_back({{"angle_deg", angle * kDegPerRad}});
  nlohmann::json path = nlohmann::json::array();
  for (int facet : beam.path) path.push_back(facet_names.at(static_cast<size_t>(facet)));
  nlohmann::json out = {
      {"id", trace.exit_beam},
      {"pixel", trace.pixel ? nlohmann::json::array({trace.pixel->x(), trace.pixel->y()})
                            : nlohmann::json(nullptr)},
      {"visible", trace.visible},
      {"flux_W", trace.flux_w},
      {"image_W", trace.image_w},
      {"outside_W", trace.outside_w},
      {"hole_W", trace.hole_w},
      {"masked_W", trace.masked_w},
      {"path", path},
      {"events", beam.events},
      {"direction", vector_json(beam.direction_in_rig)},
      {"screen_hit",
       beam.screen ? vector_json(beam.screen->centroid_in_rig) : nlohmann::json(nullptr)},
      {"protrusions", protrusions}};
  if (!trace.on_screen) out["not_on_screen"] = true;
  return out;
}

}  // namespace

nlohmann::json sensor_to_json(const SensorSettings& sensor) {
  return {{"exposure_s", sensor.exposure_s},         {"gain_e_per_J", sensor.gain_e_per_j},
          {"full_well_e", sensor.full_well_e},       {"read_noise_e", sensor.read_noise_e},
          {"black_level_dn", sensor.black_level_dn}, {"bits", sensor.bits},
          {"dn_per_e", effective_dn_per_e(sensor)},  {"gamma", sensor.gamma},
          {"noise", on_off(sensor.noise)},           {"speckle_grain_px", sensor.speckle_grain_px}};
}

nlohmann::json render_options_to_json(const RenderOptions& options, const std::string& mask_path) {
  return {{"blur_sigma_px", options.blur_sigma_px},
          {"max_cell_px", options.max_cell_px},
          {"ambient_e_per_px", options.ambient_e_per_px},
          {"mask", mask_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(mask_path)}};
}

nlohmann::json render_truth_to_json(const RenderRecord& record) {
  const forward::TraceResult& result = *record.result;
  const RenderedLight& light = *record.light;
  nlohmann::json traces = nlohmann::json::array();
  for (const RenderedTrace& trace : light.traces) {
    traces.push_back(trace_json(trace, result.exit_beams.at(static_cast<size_t>(trace.exit_beam)),
                                result.facet_names, *record.rig));
  }
  const EnergyTotals& t = light.totals;
  nlohmann::json out = {{"format", kRenderTruthFormat},
                        {"seed", record.seed},
                        {"image_size", {record.rig->camera.width_px, record.rig->camera.height_px}},
                        {"sensor", sensor_to_json(record.sensor)},
                        {"render", render_options_to_json(record.options, record.mask_path)},
                        {"energy",
                         {{"screen_W", t.screen_w},
                          {"image_W", t.image_w},
                          {"outside_W", t.outside_w},
                          {"hole_W", t.hole_w},
                          {"masked_W", t.masked_w},
                          {"not_on_screen_W", t.not_on_screen_w},
                          {"input_W", result.energy.input_w}}},
                        {"traces", traces},
                        {"rig", rig_to_json(*record.rig)}};
  out["render"]["beam_profile"] = {{"kind", beam_profile_name(record.beam_profile.kind)},
                                   {"radius_1e2_mm", record.beam_profile.radius_1e2_mm}};
  if (record.scene) out["scene"] = forward::scene_to_json(*record.scene);
  return out;
}

}  // namespace facetlab::render
