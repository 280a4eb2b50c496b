#pragma once

// The whole of `facetlab reconstruct` short of argv, shared with `facetlab batch`: read the
// CAD stone and the rigs, detect the traces in each photo (or read detections written by
// `facetlab detect`), fit, and render the fitted-stone JSON and the HTML report. Nothing is
// written here; bad input throws InputError with one line naming the file.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "inverse/reconstruct.h"
#include "rig/rig.h"
#include "tools/detection_options.h"

namespace facetlab::cli {

struct PhotoInput {
  std::string path;  // a photo (PNG, TIFF, JPEG) or a detections JSON (ends in .json)
  std::string rig;   // its rig file
  double turn_deg = 0.0;
};

struct ReconstructJob {
  std::vector<PhotoInput> photos;
  std::string stone;                 // CAD: stone JSON or GemCad .asc
  double girdle_diameter_mm = 10.0;  // the real size of a GemCad .asc CAD
  DetectionSettings detection;
  inverse::ReconstructOptions options;
  std::string report_title;   // empty: from the stone and photo names
  nlohmann::json provenance;  // set at the fitted JSON's top level when not null
};

struct ReconstructJobOutput {
  inverse::ReconstructResult result;
  std::string fitted_json;  // the fitted stone with its fit section
  std::string report_html;
  std::string summary;  // a few lines for a terminal
};

// Detects the traces in a photo file (vision/detect_photo.h) as the fit takes them.
std::vector<inverse::DetectedTrace> detect_in_photo(const std::string& path, const rig::Rig& rig,
                                                    const DetectionSettings& settings);

// Reads the detections JSON of `facetlab detect` (docs/formats.md "Detections").
std::vector<inverse::DetectedTrace> read_detections_file(const std::string& path);

ReconstructJobOutput run_reconstruct_job(const ReconstructJob& job);

}  // namespace facetlab::cli
