#include "tools/batch_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "forward/stone_file.h"
#include "rig/rig_json.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/elapsed.h"
#include "tools/fit_options.h"
#include "tools/manifest_csv.h"
#include "tools/reconstruct_job.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace facetlab::cli {
namespace {

namespace fs = std::filesystem;

struct BatchArguments {
  std::string manifest, rig, stone, out;
  int jobs = 1;
  double girdle_diameter_mm = forward::AscOptions{}.girdle_diameter_mm;
  OutputStyle style;
  DetectionSettings detection;
  inverse::ReconstructOptions options;
  const CLI::App* command = nullptr;  // for the provenance of each fitted stone
};

struct SampleOutcome {
  bool ok = false;  // fitted and its files written (its status may still be unreliable)
  std::string status = "failed";  // "ok", "unreliable" or "failed"
  double rms_px = NAN;
  std::vector<inverse::FittedParameter> parameters;
  std::string error;  // one line, empty for an ok sample: why it failed or is unreliable
  double time_s = 0.0;
};

// A message as one CSV cell and one stderr line: line breaks become spaces.
std::string one_line(std::string message) {
  std::replace(message.begin(), message.end(), '\n', ' ');
  std::replace(message.begin(), message.end(), '\r', ' ');
  return message;
}

// The shortest text that reads back as the same double (as the fitted JSON prints it), so
// a summary cell equals the JSON value exactly; empty for a value that is not finite (the
// JSON's null).
std::string number_text(double value) {
  if (!std::isfinite(value)) return "";
  char buffer[32];
  const std::to_chars_result printed = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, printed.ptr);
}

std::string line_place(const ManifestSample& sample) {
  return "line " + std::to_string(sample.line);
}

// One job per sample. Every rig and CAD file named is read here once, so that a bad one is
// bad input (exit 2) before any sample runs or anything is written; the photos are the
// samples' own data and fail only their sample.
std::vector<ReconstructJob> plan_jobs(const BatchArguments& a,
                                      const std::vector<ManifestSample>& samples) {
  std::set<std::string> rigs, stones;
  std::vector<ReconstructJob> jobs;
  for (const ManifestSample& sample : samples) {
    PhotoInput photo;
    photo.path = sample.photo;
    photo.rig = sample.rig.empty() ? a.rig : sample.rig;
    photo.turn_deg = sample.turn_deg;
    const std::string stone = sample.stone.empty() ? a.stone : sample.stone;
    if (photo.rig.empty())
      throw InputError(located(
          a.manifest, line_place(sample),
          "sample '" + sample.id + "' has no rig (give --rig or fill the manifest's rig column)"));
    if (stone.empty())
      throw InputError(
          located(a.manifest, line_place(sample),
                  "sample '" + sample.id +
                      "' has no CAD (give --stone or fill the manifest's stone column)"));
    rigs.insert(photo.rig);
    stones.insert(stone);
    ReconstructJob job;
    job.photos = {photo};
    job.stone = stone;
    job.girdle_diameter_mm = a.girdle_diameter_mm;
    job.detection = a.detection;
    job.options = a.options;
    job.report_title = "facetlab batch: sample " + sample.id + " (" + sample.photo + ")";
    jobs.push_back(std::move(job));
  }
  for (const std::string& rig : rigs) rig::read_rig_file(rig);
  forward::AscOptions asc;
  asc.girdle_diameter_mm = a.girdle_diameter_mm;
  for (const std::string& stone : stones) forward::read_stone_file(stone, asc);
  return jobs;
}

void prepare_out_dir(const std::string& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InputError(located(out, "", "exists and is not a directory"));
  fs::create_directories(out, ec);
  if (ec) throw InputError(located(out, "", "cannot create the directory: " + ec.message()));
}

// A failed sample must not leave the outputs of an earlier run looking like its own.
void remove_outputs(const fs::path& sample_dir) {
  std::error_code ignored;
  fs::remove(sample_dir / "fitted.json", ignored);
  fs::remove(sample_dir / "report.html", ignored);
}

// The provenance of one sample's fitted stone: the batch's command and options, the
// sample's own inputs (the manifest, its CAD, rig and photo, the mask).
nlohmann::json sample_provenance(const BatchArguments& a, const ReconstructJob& job) {
  std::vector<std::string> inputs = {a.manifest, job.stone};
  for (const PhotoInput& photo : job.photos) {
    inputs.push_back(photo.rig);
    inputs.push_back(photo.path);
  }
  if (!a.detection.mask_path.empty()) inputs.push_back(a.detection.mask_path);
  return command_provenance(*a.command, inputs);
}

SampleOutcome run_sample(const BatchArguments& a, ReconstructJob job, const fs::path& sample_dir) {
  const auto start = std::chrono::steady_clock::now();
  SampleOutcome outcome;
  try {
    job.provenance = sample_provenance(a, job);
    const ReconstructJobOutput output = run_reconstruct_job(job);
    std::error_code ec;
    fs::create_directories(sample_dir, ec);
    if (ec)
      throw InputError(
          located(sample_dir.string(), "", "cannot create the directory: " + ec.message()));
    write_file_atomically((sample_dir / "fitted.json").string(), output.fitted_json);
    write_file_atomically((sample_dir / "report.html").string(), output.report_html);
    outcome.ok = true;
    outcome.status = output.result.status;
    for (const std::string& reason : output.result.status_reasons)
      outcome.error += (outcome.error.empty() ? "" : " ") + one_line(reason);
    outcome.rms_px = output.result.rms_px;
    outcome.parameters = output.result.parameters;
  } catch (const std::exception& e) {
    outcome.error = one_line(e.what());
  } catch (...) {
    outcome.error = "unknown error";
  }
  if (!outcome.ok) {
    if (outcome.error.empty()) outcome.error = "unknown error";
    remove_outputs(sample_dir);
  }
  outcome.time_s = seconds_since(start);
  return outcome;
}

// "[3/20] sample_7: ok, rms 0.26 px, 1.1 s", "[5/20] sample_9: unreliable, rms 1.90 px,
// 1.2 s: reasons" or "[4/20] sample_8: failed, 0.0 s: reason".
std::string progress_line(std::size_t finished, std::size_t total, const std::string& id,
                          const SampleOutcome& outcome) {
  char numbers[96];
  if (outcome.ok)
    std::snprintf(numbers, sizeof numbers, "%s, rms %.2f px, %.1f s%s", outcome.status.c_str(),
                  outcome.rms_px, outcome.time_s, outcome.error.empty() ? "" : ": ");
  else
    std::snprintf(numbers, sizeof numbers, "failed, %.1f s: ", outcome.time_s);
  return "[" + std::to_string(finished) + "/" + std::to_string(total) + "] " + id + ": " + numbers +
         outcome.error + "\n";
}

// Workers take the next sample until none is left; each sample is one run_reconstruct_job,
// which shares nothing mutable with the others. Outcomes land in manifest order.
std::vector<SampleOutcome> run_samples(const BatchArguments& a,
                                       const std::vector<ManifestSample>& samples,
                                       const std::vector<ReconstructJob>& jobs) {
  std::vector<SampleOutcome> outcomes(samples.size());
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;  // one whole line at a time on stderr
  std::size_t finished = 0;
  auto worker = [&] {
    for (std::size_t i = next++; i < samples.size(); i = next++) {
      outcomes[i] = run_sample(a, jobs[i], fs::path(a.out) / samples[i].id);
      const std::lock_guard<std::mutex> lock(progress_mutex);
      ++finished;
      if (!a.style.quiet)
        std::cerr << progress_line(finished, samples.size(), samples[i].id, outcomes[i])
                  << std::flush;
    }
  };
  const std::size_t threads =
      std::min<std::size_t>(static_cast<std::size_t>(a.jobs), samples.size());
  std::vector<std::thread> helpers;
  for (std::size_t t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back(worker);
    } catch (const std::system_error&) {
      break;  // no more threads to be had: the ones running share the samples
    }
  }
  worker();  // this thread is the first of the N
  for (std::thread& helper : helpers) helper.join();
  return outcomes;
}

// The union of the ok samples' parameter names, in the order they first appear in manifest
// order: for one CAD that is exactly the first ok sample's list; a per-sample CAD with other
// parameters adds columns (empty for the samples without them) instead of losing values.
std::vector<std::string> parameter_columns(const std::vector<SampleOutcome>& outcomes) {
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (const SampleOutcome& outcome : outcomes) {
    for (const inverse::FittedParameter& p : outcome.parameters)
      if (seen.insert(p.name).second) names.push_back(p.name);
  }
  return names;
}

std::string summary_csv(const std::vector<ManifestSample>& samples,
                        const std::vector<SampleOutcome>& outcomes) {
  const std::vector<std::string> columns = parameter_columns(outcomes);
  std::string out = "id,status,rms_px";
  for (const std::string& name : columns) out += "," + csv_field(name);
  out += ",error\n";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const SampleOutcome& outcome = outcomes[i];
    std::map<std::string, double> value_of;
    for (const inverse::FittedParameter& p : outcome.parameters) value_of[p.name] = p.value;
    out += csv_field(samples[i].id) + "," + outcome.status + ",";
    out += outcome.ok ? number_text(outcome.rms_px) : "";
    for (const std::string& name : columns) {
      const auto it = value_of.find(name);
      out += "," + (it == value_of.end() ? std::string() : number_text(it->second));
    }
    out += "," + csv_field(outcome.error) + "\n";
  }
  return out;
}

void run_batch(const BatchArguments& a) {
  const std::vector<ManifestSample> samples = read_manifest_file(a.manifest);
  const std::vector<ReconstructJob> jobs = plan_jobs(a, samples);
  prepare_out_dir(a.out);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<SampleOutcome> outcomes = run_samples(a, samples, jobs);
  const std::string summary_path = (fs::path(a.out) / "summary.csv").string();
  write_file_atomically(summary_path, summary_csv(samples, outcomes));
  auto counted = [&outcomes](const char* status) {
    return static_cast<std::size_t>(
        std::count_if(outcomes.begin(), outcomes.end(),
                      [status](const SampleOutcome& o) { return o.status == status; }));
  };
  const std::size_t ok = counted("ok"), unreliable = counted("unreliable"),
                    failed = counted("failed");
  char totals[128];
  std::snprintf(totals, sizeof totals, "%zu ok, %zu unreliable, %zu failed, %.1f s", ok, unreliable,
                failed, seconds_since(start));
  print_summary(a.style, "wrote " + summary_path + ": " + totals + "\n",
                {{"samples", samples.size()},
                 {"ok", ok},
                 {"unreliable", unreliable},
                 {"failed", failed},
                 {"time_s", seconds_since(start)},
                 {"outputs", {summary_path}}});
  // The CLI turns any other exception into exit code 1 (tools/cli.cc), as reconstruct does
  // for a fit that is not ok.
  if (ok < samples.size())
    throw std::runtime_error("batch: " + std::to_string(samples.size() - ok) + " of " +
                             std::to_string(samples.size()) + " samples not ok (" +
                             std::to_string(unreliable) + " unreliable, " + std::to_string(failed) +
                             " failed; see " + summary_path + ")");
}

}  // namespace

void add_batch_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "batch",
      "Reconstruct every sample of a manifest (one photo each) into DIR/<id>/fitted.json and "
      "report.html, and write DIR/summary.csv");
  auto a = std::make_shared<BatchArguments>();
  a->command = command;
  command
      ->add_option("--manifest", a->manifest,
                   "CSV with a header: columns id,photo required (photo: a photo or a "
                   "detections JSON); rig, stone, turn_deg optional per sample; relative "
                   "paths are taken from the manifest's folder")
      ->required();
  command->add_option("--rig", a->rig, "Rig JSON for the samples whose manifest row names none");
  command->add_option("--stone", a->stone,
                      "CAD stone (stone JSON or GemCad .asc) for the samples whose manifest row "
                      "names none");
  command->add_option("--out,-o", a->out, "Folder to write: summary.csv and one folder per sample")
      ->required();
  command->add_option("-j,--jobs", a->jobs, "Samples reconstructed at once (worker threads)")
      ->capture_default_str()
      ->check(whole_number_between(1, 1024));
  add_girdle_diameter_option(command, &a->girdle_diameter_mm);
  add_fit_options(command, &a->options, &a->detection);
  add_output_flags(command, &a->style);
  command->callback([a] { run_batch(*a); });
}

}  // namespace facetlab::cli
