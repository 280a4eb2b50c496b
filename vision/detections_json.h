#pragma once

// The detections file (docs/formats.md "Detections"): per trace {pixel, sigma_px, flux, saturated,
// screen, direction, protrusions: [{angle_deg, strength}]} plus id, area_px, moments,
// peak_snr and how the centre was found. screen and direction come from the rig's maps
// and are null where a map fails (a pixel whose ray misses the screen).

#include <nlohmann/json.hpp>
#include <vector>

#include "rig/rig.h"
#include "vision/protrusions.h"

namespace facetlab::vision {

inline constexpr const char* kDetectionsFormat = "facetlab.detections/1";

nlohmann::json detections_to_json(const DetectionResult& result,
                                  const std::vector<std::vector<Protrusion>>& protrusions,
                                  const rig::Rig& rig);

}  // namespace facetlab::vision
