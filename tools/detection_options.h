#pragma once

// The detection options `detect`, `reconstruct` and `batch` share, and the request they
// make of vision::detect_photo.

#include <string>

#include "tools/cli_fwd.h"
#include "vision/detect_photo.h"

namespace facetlab::cli {

struct DetectionSettings {
  double gamma = 1.0;
  double min_snr = 6.0;
  double gain_e_per_dn = 0.0;    // 0: not given, estimated from the background
  double saturation_code = 0.0;  // 0: not given, the top code
  double black_level_dn = 0.0;
  std::string mask_path;  // empty: no mask; black (0) pixels are ignored
};

// --mask, --gamma, --min-snr, --gain, --saturation-code and --black-level, each checked.
void add_detection_options(CLI::App* command, DetectionSettings* settings);

// The request for one photo file (and the mask file, if any); reads both.
vision::DetectPhotoRequest detection_request(const std::string& photo_path,
                                             const DetectionSettings& settings);

}  // namespace facetlab::cli
