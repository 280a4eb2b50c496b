#include "tools/detect_command.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>

#include "rig/rig_json.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/detection_options.h"
#include "tools/file_names.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/provenance.h"
#include "vision/detect_photo.h"
#include "vision/overlay.h"

namespace facetlab::cli {
namespace {

struct DetectArguments {
  std::string photo, rig, out, overlay;
  DetectionSettings detection;
  OutputStyle style;
  const CLI::App* command = nullptr;  // for the provenance of the detections
};

void check_arguments(const DetectArguments& a) {
  if (!a.overlay.empty() && !ends_with_ignoring_case(a.overlay, ".png")) {
    throw InputError(
        located(a.overlay, "", "--overlay writes PNG: the file name must end in .png"));
  }
  check_output_file("--out", a.out);
  check_output_file("--overlay", a.overlay);
}

void run_detect(const DetectArguments& a) {
  check_arguments(a);
  const rig::Rig rig = rig::read_rig_file(a.rig);
  const vision::DetectPhotoResult result =
      vision::detect_photo(detection_request(a.photo, a.detection), rig);
  std::vector<std::string> inputs = {a.photo, a.rig};
  if (!a.detection.mask_path.empty()) inputs.push_back(a.detection.mask_path);
  // Both outputs are built before either is written.
  const std::string json_text =
      dump_json(with_provenance(result.json, command_provenance(*a.command, inputs)));
  std::string png;
  if (!a.overlay.empty()) png = vision::overlay_png(result.detections, result.protrusions);
  write_file_atomically(a.out, json_text);
  if (!a.overlay.empty()) write_file_atomically(a.overlay, png);
  for (const auto& w : result.warnings) warn(w);
  std::size_t saturated = 0, with_protrusions = 0;
  for (std::size_t i = 0; i < result.detections.traces.size(); ++i) {
    saturated += result.detections.traces[i].saturated ? 1 : 0;
    with_protrusions += result.protrusions[i].empty() ? 0 : 1;
  }
  nlohmann::json outputs = {a.out};
  if (!a.overlay.empty()) outputs.push_back(a.overlay);
  print_summary(a.style,
                "detected " + std::to_string(result.detections.traces.size()) + " traces (" +
                    std::to_string(saturated) + " saturated, " + std::to_string(with_protrusions) +
                    " with protrusions); wrote " + a.out +
                    (a.overlay.empty() ? "" : " and " + a.overlay) + "\n",
                {{"traces", result.detections.traces.size()},
                 {"saturated", saturated},
                 {"with_protrusions", with_protrusions},
                 {"warnings", result.warnings},
                 {"outputs", outputs}});
}

}  // namespace

void add_detect_command(CLI::App& app) {
  auto* detect = app.add_subcommand(
      "detect", "Find the beam traces and their protrusions in a photo of the screen");
  auto a = std::make_shared<DetectArguments>();
  a->command = detect;
  detect->add_option("--photo", a->photo, "Photo of the screen: 8- or 16-bit PNG/TIFF/JPEG")
      ->required();
  detect->add_option("--rig", a->rig, "Rig JSON (facetlab.rig/1): camera, screen, laser")
      ->required();
  detect->add_option("--out,-o", a->out, "Detections JSON to write")->required();
  detect->add_option("--overlay", a->overlay, "Overlay PNG to write (photo + detections)");
  add_detection_options(detect, &a->detection);
  add_output_flags(detect, &a->style);
  detect->callback([a] { run_detect(*a); });
}

}  // namespace facetlab::cli
