#include "forward/trace_json.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "forward/scene_json.h"
#include "util/json_access.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

using nlohmann::json;

const std::string& facet_name(const std::vector<std::string>& names, int index) {
  if (index < 0 || static_cast<size_t>(index) >= names.size()) {
    throw std::out_of_range("trace result names facet " + std::to_string(index) + " of " +
                            std::to_string(names.size()));
  }
  return names[static_cast<size_t>(index)];
}

// A facet name, or null for "no facet" (-1).
json optional_facet_name(const std::vector<std::string>& names, int index) {
  if (index < 0) return nullptr;
  return facet_name(names, index);
}

json to_json4(const Eigen::Vector4d& v) {
  return {v[0], v[1], v[2], v[3]};
}

json points_to_json(const std::vector<Eigen::Vector3d>& points) {
  json out = json::array();
  for (const auto& p : points) out.push_back(to_json(p));
  return out;
}

json screen_trace_to_json(const ScreenTrace& trace) {
  return {{"polygon", points_to_json(trace.polygon_in_rig)},
          {"centroid", to_json(trace.centroid_in_rig)},
          {"area_mm2", trace.area_mm2},
          {"irradiance_W_per_mm2", trace.irradiance_w_per_mm2}};
}

const char* protrusion_end_name(ProtrusionEnd end) {
  switch (end) {
    case ProtrusionEnd::kTrace:
      return "trace";
    case ProtrusionEnd::kTotalReflection:
      return "total_reflection";
    case ProtrusionEnd::kDiverged:
      return "diverged";
  }
  return "trace";
}

json protrusion_to_json(const Protrusion& p, const std::vector<std::string>& names) {
  json curve = json::array();
  for (const ProtrusionPoint& point : p.curve) {
    curve.push_back(
        {{"turn_deg", point.turn_rad * kDegPerRad},
         {"direction", to_json(point.direction_in_rig)},
         {"screen", point.screen_in_rig ? to_json(*point.screen_in_rig) : json(nullptr)},
         {"flux_rel", point.flux_rel}});
  }
  json out = {{"edge", {facet_name(names, p.facet_a), facet_name(names, p.facet_b)}},
              {"tangent", to_json(p.tangent_in_rig)},
              {"end", protrusion_end_name(p.end)},
              {"step", p.step},
              {"turn_deg", p.turn_rad * kDegPerRad},
              {"end_turn_deg", p.end_turn_rad * kDegPerRad},
              {"screen_tangent",
               p.screen_tangent_in_rig ? to_json(*p.screen_tangent_in_rig) : json(nullptr)},
              {"curve", curve}};
  if (p.exact_cone) {
    out["cone"] = {
        {"apex", to_json(p.cone_apex_in_rig)},
        {"axis", to_json(p.cone_axis_in_rig)},
        {"half_angle_deg", std::acos(std::clamp(p.cone_cos_half_angle, -1.0, 1.0)) * kDegPerRad}};
  }
  return out;
}

json exit_beam_to_json(const ExitBeam& beam, const std::vector<std::string>& names) {
  json path = json::array();
  for (int facet : beam.path) path.push_back(facet_name(names, facet));
  json edges = json::array();
  for (const auto& edge : beam.edges)
    edges.push_back({facet_name(names, edge.facet_a), facet_name(names, edge.facet_b)});
  json protrusions = json::array();
  for (const Protrusion& p : beam.protrusions) protrusions.push_back(protrusion_to_json(p, names));
  json out = {
      {"direction", to_json(beam.direction_in_rig)},
      {"flux_W", beam.flux_w},
      {"stokes_W", to_json4(beam.stokes_w)},
      {"area_mm2", beam.area_mm2},
      {"path", path},
      {"events", beam.events},
      {"screen_hit", beam.screen ? to_json(beam.screen->centroid_in_rig) : json(nullptr)},
      // Empty unless the scene models rounded edges (docs/protrusions.md).
      {"protrusions", protrusions},
      {"edges", edges},
      {"wavelength_nm", beam.wavelength_nm},
      {"depth", beam.depth},
      {"exit_facet", beam.path.empty() ? json(nullptr) : json(facet_name(names, beam.path.back()))},
      {"input_beam", beam.input_beam},
      {"s_axis", to_json(beam.s_axis_in_rig)},
      {"centroid", to_json(beam.centroid_in_rig)},
      {"cross_section", points_to_json(beam.cross_section_in_rig)},
  };
  if (beam.screen) out["screen"] = screen_trace_to_json(*beam.screen);
  if (beam.tree_node >= 0) out["tree_node"] = beam.tree_node;
  return out;
}

json energy_to_json(const EnergyBalance& energy) {
  return {{"input_W", energy.input_w},       {"exited_W", energy.exited_w},
          {"absorbed_W", energy.absorbed_w}, {"untraced_W", energy.untraced_w},
          {"missed_W", energy.missed_w},     {"relative_error", energy.relative_error()}};
}

json mueller_to_json(const Eigen::Matrix4d& m) {
  json rows = json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

}  // namespace

json traces_to_json(const TraceResult& result, const Scene& scene) {
  json beams = json::array();
  for (const auto& beam : result.exit_beams)
    beams.push_back(exit_beam_to_json(beam, result.facet_names));
  json document;
  document["format"] = kTracesFormat;
  document["model"] = {{"polarisation", result.polarisation},
                       {"absorption", result.absorption},
                       {"dispersion", result.dispersion},
                       {"edges", edge_model_name(scene.model.edges)}};
  document["beams_created"] = result.beams_created;
  document["stopped_by_beam_limit"] = result.stopped_by_beam_limit;
  document["energy"] = energy_to_json(result.energy);
  document["facet_names"] = result.facet_names;
  document["exit_beams"] = beams;
  document["scene"] = scene_to_json(scene);
  return document;
}

json tree_to_json(const BeamTree& tree, const std::vector<std::string>& facet_names) {
  json nodes = json::array();
  for (size_t i = 0; i < tree.nodes.size(); ++i) {
    const BeamTreeNode& node = tree.nodes[i];
    nodes.push_back({
        {"index", i},
        {"parent", node.parent < 0 ? json(nullptr) : json(node.parent)},
        {"edge", node.edge == ' ' ? json(nullptr) : json(std::string(1, node.edge))},
        {"facet", optional_facet_name(facet_names, node.facet)},
        {"depth", node.depth},
        {"is_input", node.is_input},
        {"is_exit", node.is_exit},
        // Tree nodes are in the stone frame (the tracer works there); the key says so.
        {"direction_in_stone", to_json(node.direction_in_stone)},
        {"stokes_W", to_json4(node.stokes_w)},
        {"mueller", mueller_to_json(node.mueller)},
        {"area_mm2", node.area_mm2},
    });
  }
  return {{"format", kBeamTreeFormat}, {"facet_names", facet_names}, {"nodes", nodes}};
}

}  // namespace facetlab::forward
