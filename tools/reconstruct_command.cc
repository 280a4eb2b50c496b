#include "tools/reconstruct_command.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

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
  bool quiet = false;
  DetectionSettings detection;
  inverse::ReconstructOptions options;
};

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
  check_fit_options(a.options, a.detection);
  ReconstructJob job;
  job.photos = photo_inputs(a);
  job.stone = a.stone;
  job.detection = a.detection;
  job.options = a.options;
  if (!a.quiet) job.options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  const ReconstructJobOutput output = run_reconstruct_job(job);
  // Both outputs exist in memory before either is written.
  write_file_atomically(a.out, output.fitted_json);
  if (!a.report.empty()) write_file_atomically(a.report, output.report_html);
  std::cout << output.summary;
  std::cerr << "wrote " << a.out << (a.report.empty() ? "" : " and " + a.report) << "\n";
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
  command
      ->add_option("--photo", a->photos,
                   "Photo of the screen (PNG/TIFF/JPEG), or detections JSON from 'facetlab "
                   "detect'; repeat for several photos fitted jointly")
      ->required();
  command->add_option("--rig", a->rigs, "Rig JSON: one for all photos, or one per photo")
      ->required();
  command->add_option("--stone", a->stone, "CAD stone: stone JSON or GemCad .asc")->required();
  command->add_option("--out", a->out, "Fitted stone JSON to write (with its fit section)")
      ->required();
  command->add_option("--report", a->report, "HTML report to write (opens in a browser)");
  command->add_option("--turn-deg", a->turns_deg,
                      "Per photo: how far the stone is turned on its seat about the rig's z "
                      "axis (deg)");
  command->add_flag("--quiet", a->quiet, "No progress lines on stderr");
  add_fit_options(command, &a->options, &a->detection);
  command->callback([a] { run_reconstruct(*a); });
}

}  // namespace facetlab::cli
