#pragma once

// The whole of `facetlab detect` short of argv and files: decode the photo (and mask),
// check it against the rig, detect traces and protrusions, and build the detections JSON.
// Bad input throws InputError with a one-line message naming the file.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rig/rig.h"
#include "vision/detections_json.h"
#include "vision/protrusions.h"
#include "vision/trace_detector.h"

namespace facetlab::vision {

struct DetectPhotoRequest {
  std::string photo_bytes;
  std::string photo_name;  // for messages
  std::string mask_bytes;  // empty: no mask; black (0) mask pixels are ignored, others used
  std::string mask_name;
  Linearisation linearisation;
  DetectOptions detect;  // its max_saturated_fraction refuses an over-exposed photo
  ProtrusionOptions protrusions;
};

struct DetectPhotoResult {
  DetectionResult detections;
  std::vector<std::vector<Protrusion>> protrusions;
  nlohmann::json json;
  std::vector<std::string> warnings;  // e.g. no traces found
};

// Decodes 8/16-bit PNG, TIFF, JPEG ... (cv::imdecode, any depth, any colour).
cv::Mat decode_image(const std::string& bytes, const std::string& name);

// The laser hole as a circle in pixels: the rim of the screen's hole projected through the
// camera; nullopt when the rig has no hole or it does not project.
std::optional<PixelCircle> hole_in_pixels(const rig::Rig& rig);

DetectPhotoResult detect_photo(const DetectPhotoRequest& request, const rig::Rig& rig);

}  // namespace facetlab::vision
