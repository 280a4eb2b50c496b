#include "tools/reconstruct_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "forward/stone_file.h"
#include "inverse/fit_json.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/fit_options.h"
#include "tools/reconstruct_job.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace facetlab::cli {
namespace {

struct ReconstructArguments {
  std::vector<std::string> photos, rigs;
  std::vector<double> turns_deg;
  std::string stone, out, report;
  double girdle_diameter_mm = forward::AscOptions{}.girdle_diameter_mm;
  OutputStyle style;
  DetectionSettings detection;
  inverse::ReconstructOptions options;
  const CLI::App* command = nullptr;  // for the provenance of the fitted stone
};

// Every file the fit reads, for its provenance: the CAD, the rigs, the photos and the mask.
std::vector<std::string> input_files(const ReconstructArguments& a) {
  std::vector<std::string> inputs = {a.stone};
  for (const std::string& rig : a.rigs)
    if (std::find(inputs.begin(), inputs.end(), rig) == inputs.end()) inputs.push_back(rig);
  inputs.insert(inputs.end(), a.photos.begin(), a.photos.end());
  if (!a.detection.mask_path.empty()) inputs.push_back(a.detection.mask_path);
  return inputs;
}

// One rig for all photos, or one per photo; turns likewise (default 0).
std::vector<PhotoInput> photo_inputs(const ReconstructArguments& a) {
  if (a.rigs.size() != 1 && a.rigs.size() != a.photos.size())
    throw InputError("reconstruct: give one --rig for all photos or one per --photo (" +
                     std::to_string(a.photos.size()) + " photos, " + std::to_string(a.rigs.size()) +
                     " rigs)");
  if (!a.turns_deg.empty() && a.turns_deg.size() != a.photos.size())
    throw InputError("reconstruct: give one --turn-deg per --photo or none");
  std::vector<PhotoInput> inputs;
  for (std::size_t i = 0; i < a.photos.size(); ++i) {
    PhotoInput input;
    input.path = a.photos[i];
    input.rig = a.rigs.size() == 1 ? a.rigs[0] : a.rigs[i];
    input.turn_deg = a.turns_deg.empty() ? 0.0 : a.turns_deg[i];
    inputs.push_back(input);
  }
  return inputs;
}

void run_reconstruct(ReconstructArguments& a) {
  check_output_file("--out", a.out);
  check_output_file("--report", a.report);
  ReconstructJob job;
  job.photos = photo_inputs(a);
  job.stone = a.stone;
  job.girdle_diameter_mm = a.girdle_diameter_mm;
  job.detection = a.detection;
  job.options = a.options;
  job.provenance = command_provenance(*a.command, input_files(a));
  const OutputStyle style = a.style;
  job.options.progress = [style](const std::string& line) { progress(style, line); };
  const ReconstructJobOutput output = run_reconstruct_job(job);
  // Both outputs exist in memory before either is written.
  write_file_atomically(a.out, output.fitted_json);
  if (!a.report.empty()) write_file_atomically(a.report, output.report_html);
  nlohmann::json summary = inverse::fit_section_json(output.result, a.options);
  summary.erase("residuals");
  summary["outputs"] = {a.out};
  if (!a.report.empty()) summary["outputs"].push_back(a.report);
  print_summary(
      a.style,
      output.summary + "wrote " + a.out + (a.report.empty() ? "" : " and " + a.report) + "\n",
      summary);
  // Written in full, and exit 1 (tools/cli.cc): a script must not take it for a measurement.
  if (!output.result.ok())
    throw std::runtime_error("reconstruct: the fit is " + output.result.status + ": " +
                             output.result.status_reasons.front() + " (" + a.out + ")");
}

}  // namespace

void add_reconstruct_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "reconstruct", "Fit the stone's facets to the traces in screen photo(s), from the CAD");
  auto a = std::make_shared<ReconstructArguments>();
  a->command = command;
  command
      ->add_option("--photo", a->photos,
                   "Photo of the screen (PNG/TIFF/JPEG), or detections JSON from 'facetlab "
                   "detect'; repeat for several photos fitted jointly")
      ->required();
  command->add_option("--rig", a->rigs, "Rig JSON: one for all photos, or one per photo")
      ->required();
  command->add_option("--stone", a->stone, "CAD stone: stone JSON or GemCad .asc")->required();
  command->add_option("--out,-o", a->out, "Fitted stone JSON to write (with its fit section)")
      ->required();
  command->add_option("--report", a->report, "HTML report to write (opens in a browser)");
  command
      ->add_option("--turn-deg", a->turns_deg,
                   "Per photo: how far the stone is turned on its seat about the rig's z "
                   "axis (deg)")
      ->check(finite_number());
  add_girdle_diameter_option(command, &a->girdle_diameter_mm);
  add_fit_options(command, &a->options, &a->detection);
  add_output_flags(command, &a->style);
  command->callback([a] { run_reconstruct(*a); });
}

}  // namespace facetlab::cli
