#include "tools/trace_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "forward/scene_json.h"
#include "forward/stone_file.h"
#include "forward/trace_json.h"
#include "forward/tracer.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/file_names.h"
#include "tools/polar_plot.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/provenance.h"

namespace facetlab::cli {
namespace {

// Checked before tracing, so that a long trace is not wasted on an output that cannot be written.
void require_png(const std::string& option, const std::string& path) {
  if (!path.empty() && !ends_with_ignoring_case(path, ".png")) {
    throw InputError(located(path, "", option + " writes PNG: the file name must end in .png"));
  }
}

std::string scientific(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6e", value);
  return buffer;
}

std::string percent_of(double part, double whole) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.4f%%", whole > 0 ? 100.0 * part / whole : 0.0);
  return buffer;
}

std::string summary_text(const forward::TraceResult& result, size_t input_beams) {
  const forward::EnergyBalance& e = result.energy;
  std::ostringstream out;
  out << "traced " << input_beams << " input beam" << (input_beams == 1 ? "" : "s") << ": "
      << result.exit_beams.size() << " exit beams, " << result.beams_created << " beams created\n";
  out << "energy: input " << scientific(e.input_w) << " W = exited " << scientific(e.exited_w)
      << " (" << percent_of(e.exited_w, e.input_w) << ") + absorbed " << scientific(e.absorbed_w)
      << " (" << percent_of(e.absorbed_w, e.input_w) << ") + untraced " << scientific(e.untraced_w)
      << " + missed " << scientific(e.missed_w) << " (" << percent_of(e.missed_w, e.input_w)
      << "); balance error " << e.relative_error() << "\n";
  out << "untraced fraction: " << (e.input_w > 0 ? e.untraced_w / e.input_w : 0.0)
      << (result.stopped_by_beam_limit ? " (stopped by the beam limit: raise limits.max_beams)"
                                       : "")
      << "\n";
  return out.str();
}

// The summary as JSON: the counts, and the energy balance as the traces file states it.
nlohmann::json summary_json(const forward::TraceResult& result, size_t input_beams,
                            const nlohmann::json& energy, const std::vector<std::string>& outputs) {
  return {{"input_beams", input_beams},
          {"exit_beams", result.exit_beams.size()},
          {"beams_created", result.beams_created},
          {"stopped_by_beam_limit", result.stopped_by_beam_limit},
          {"energy", energy},
          {"outputs", outputs}};
}

}  // namespace

void add_trace_command(CLI::App& app) {
  auto* trace =
      app.add_subcommand("trace", "Trace a scene's laser beams through a stone (thesis ch. 6-7)");
  auto stone_path = std::make_shared<std::string>();
  auto scene_path = std::make_shared<std::string>();
  auto out_path = std::make_shared<std::string>();
  auto tree_path = std::make_shared<std::string>();
  auto plot_path = std::make_shared<std::string>();
  auto screen_plot_path = std::make_shared<std::string>();
  auto girdle = std::make_shared<double>(forward::AscOptions{}.girdle_diameter_mm);
  auto style = std::make_shared<OutputStyle>();
  trace->add_option("--stone", *stone_path, "Stone JSON or GemCad .asc")->required();
  trace->add_option("--scene", *scene_path, "Scene JSON (facetlab.scene/1)")->required();
  trace->add_option("--out,-o", *out_path, "Traces JSON to write (facetlab.traces/1)")->required();
  trace->add_option("--tree", *tree_path,
                    "Also record and write the beam tree (facetlab.beamtree/1)");
  trace->add_option("--plot", *plot_path,
                    "Polar plot of the exit directions (.png, thesis Fig. 4.4)");
  trace->add_option("--screen-plot", *screen_plot_path, "The traces on the scene's screen (.png)");
  add_girdle_diameter_option(trace, girdle.get());
  add_output_flags(trace, style.get());
  trace->callback([=] {
    require_png("--plot", *plot_path);
    require_png("--screen-plot", *screen_plot_path);
    check_output_file("--out", *out_path);
    check_output_file("--tree", *tree_path);
    check_output_file("--plot", *plot_path);
    check_output_file("--screen-plot", *screen_plot_path);
    forward::AscOptions asc;
    asc.girdle_diameter_mm = *girdle;
    const forward::Stone stone = forward::read_stone_file(*stone_path, asc);
    const forward::Scene scene = forward::read_scene_file(*scene_path);
    forward::TraceOptions options;
    options.record_tree = !tree_path->empty();
    const auto start = std::chrono::steady_clock::now();
    const forward::TraceResult result = forward::trace_scene(stone, scene, options);
    detail(
        *style,
        "traced in " +
            std::to_string(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()) +
            " s");

    const nlohmann::json provenance = command_provenance(*trace, {*stone_path, *scene_path});
    const nlohmann::json traces = forward::traces_to_json(result, scene);
    write_file_atomically(*out_path, dump_json(with_provenance(traces, provenance)));
    std::vector<std::string> outputs = {*out_path};
    if (!tree_path->empty()) {
      const forward::BeamTree empty_tree;
      write_file_atomically(
          *tree_path,
          dump_json(with_provenance(
              forward::tree_to_json(result.tree ? *result.tree : empty_tree, result.facet_names),
              provenance)));
      outputs.push_back(*tree_path);
    }
    if (!plot_path->empty()) {
      write_polar_plot_png(result, *plot_path);
      outputs.push_back(*plot_path);
    }
    if (!screen_plot_path->empty()) {
      write_screen_plot_png(result, scene.screen, *screen_plot_path);
      outputs.push_back(*screen_plot_path);
    }
    std::string text = summary_text(result, scene.beams.size());
    for (const std::string& o : outputs) text += "wrote " + o + "\n";
    print_summary(*style, text,
                  summary_json(result, scene.beams.size(), traces["energy"], outputs));
  });
}

}  // namespace facetlab::cli
