#include "tools/detect_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include "rig/rig_json.h"
#include "tools/file_names.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "vision/detect_photo.h"
#include "vision/overlay.h"

namespace facetlab::cli {
namespace {

struct DetectArguments {
  std::string photo, rig, out, overlay, mask;
  double gamma = 1.0;
  double min_snr = 6.0;
  double gain = 0.0;
  double saturation_code = 0.0;
  double black_level = 0.0;
};

void check_arguments(const DetectArguments& a) {
  if (!a.overlay.empty() && !ends_with_ignoring_case(a.overlay, ".png")) {
    throw InputError(
        located(a.overlay, "", "--overlay writes PNG: the file name must end in .png"));
  }
  if (!(a.gamma > 0) || !std::isfinite(a.gamma)) {
    throw InputError(located("--gamma", std::to_string(a.gamma), "must be a finite number > 0"));
  }
  if (!(a.min_snr > 0) || !std::isfinite(a.min_snr)) {
    throw InputError(
        located("--min-snr", std::to_string(a.min_snr), "must be a finite number > 0"));
  }
  if (!std::isfinite(a.black_level) || !std::isfinite(a.saturation_code) || a.saturation_code < 0) {
    throw InputError(located("--black-level/--saturation-code", "", "must be finite (and >= 0)"));
  }
  if (!(a.gain >= 0) || !std::isfinite(a.gain)) {
    throw InputError(located("--gain", std::to_string(a.gain), "must be a finite number >= 0"));
  }
}

void run_detect(const DetectArguments& a) {
  check_arguments(a);
  const rig::Rig rig = rig::read_rig_file(a.rig);
  vision::DetectPhotoRequest request;
  request.photo_bytes = read_text_file(a.photo);
  request.photo_name = a.photo;
  if (!a.mask.empty()) {
    request.mask_bytes = read_text_file(a.mask);
    request.mask_name = a.mask;
  }
  request.linearisation.gamma = a.gamma;
  request.linearisation.saturation_code = a.saturation_code;
  request.detect.min_snr = a.min_snr;
  request.detect.grow_snr = std::min(request.detect.grow_snr, 0.5 * a.min_snr);
  request.detect.gain_e_per_dn = a.gain;
  request.detect.black_level_dn = a.black_level;
  const vision::DetectPhotoResult result = vision::detect_photo(request, rig);
  // Both outputs are built before either is written.
  const std::string json_text = dump_json(result.json);
  std::string png;
  if (!a.overlay.empty()) png = vision::overlay_png(result.detections, result.protrusions);
  write_file_atomically(a.out, json_text);
  if (!a.overlay.empty()) write_file_atomically(a.overlay, png);
  for (const auto& w : result.warnings) std::cerr << "warning: " << w << "\n";
  std::size_t saturated = 0, with_protrusions = 0;
  for (std::size_t i = 0; i < result.detections.traces.size(); ++i) {
    saturated += result.detections.traces[i].saturated ? 1 : 0;
    with_protrusions += result.protrusions[i].empty() ? 0 : 1;
  }
  std::cerr << "detected " << result.detections.traces.size() << " traces (" << saturated
            << " saturated, " << with_protrusions << " with protrusions); wrote " << a.out
            << (a.overlay.empty() ? "" : " and " + a.overlay) << "\n";
}

}  // namespace

void add_detect_command(CLI::App& app) {
  auto* detect = app.add_subcommand(
      "detect", "Find the beam traces and their protrusions in a photo of the screen");
  auto a = std::make_shared<DetectArguments>();
  detect->add_option("--photo", a->photo, "Photo of the screen: 8- or 16-bit PNG/TIFF/JPEG")
      ->required();
  detect->add_option("--rig", a->rig, "Rig JSON (facetlab.rig/1): camera, screen, laser")
      ->required();
  detect->add_option("--out", a->out, "Detections JSON to write")->required();
  detect->add_option("--overlay", a->overlay, "Overlay PNG to write (photo + detections)");
  detect->add_option("--mask", a->mask,
                     "Mask image of the photo's size; non-zero pixels are ignored");
  detect->add_option("--gamma", a->gamma, "Linearisation: linear = (code/full)^gamma; 2.2 for sRGB")
      ->capture_default_str();
  detect->add_option("--min-snr", a->min_snr, "Matched-filter SNR a trace must reach")
      ->capture_default_str();
  detect->add_option("--gain", a->gain,
                     "Electrons per linear DN for photon noise (default: from the background)");
  detect->add_option("--saturation-code", a->saturation_code,
                     "Stored code at which the sensor clips (default: the top code)");
  detect->add_option("--black-level", a->black_level,
                     "Linear DN of a black pixel, for the gain estimate from the background");
  detect->callback([a] { run_detect(*a); });
}

}  // namespace facetlab::cli
