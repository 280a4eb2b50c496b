#pragma once

// The truth of a rendered photo (docs/formats.md "Render truth", docs/rendering.md): for every
// exit beam its energy centroid in the image before speckle, noise and saturation, its
// flux and where that flux went, its path and events; plus the rig, scene, sensor,
// render options and seed that made the photo.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "forward/scene.h"
#include "forward/trace_result.h"
#include "render/photo_renderer.h"
#include "render/sensor_model.h"
#include "rig/rig.h"

namespace facetlab::render {

inline constexpr const char* kRenderTruthFormat = "facetlab.render_truth/1";

struct RenderRecord {
  const rig::Rig* rig = nullptr;
  const forward::Scene* scene = nullptr;
  const forward::TraceResult* result = nullptr;
  const RenderedLight* light = nullptr;
  RenderOptions options;
  SensorSettings sensor;
  std::uint64_t seed = 0;
  std::string mask_path;     // the mask's file, when one was given
  BeamProfile beam_profile;  // the laser's profile the traces were drawn with
};

nlohmann::json sensor_to_json(const SensorSettings& sensor);
nlohmann::json render_options_to_json(const RenderOptions& options, const std::string& mask_path);

// Facet indices of paths are named from result.facet_names (an index outside it is a
// renderer/tracer bug: std::out_of_range).
nlohmann::json render_truth_to_json(const RenderRecord& record);

}  // namespace facetlab::render
