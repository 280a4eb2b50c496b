#include "tools/trace_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "forward/scene_json.h"
#include "forward/stone_file.h"
#include "forward/trace_json.h"
#include "forward/tracer.h"
#include "tools/file_names.h"
#include "tools/polar_plot.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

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
  auto girdle = std::make_shared<double>(0.0);
  trace->add_option("--stone", *stone_path, "Stone JSON or GemCad .asc")->required();
  trace->add_option("--scene", *scene_path, "Scene JSON (facetlab.scene/1)")->required();
  trace->add_option("--out,-o", *out_path, "Traces JSON to write (facetlab.traces/1)")->required();
  trace->add_option("--tree", *tree_path,
                    "Also record and write the beam tree (facetlab.beamtree/1)");
  trace->add_option("--plot", *plot_path,
                    "Polar plot of the exit directions (.png, thesis Fig. 4.4)");
  trace->add_option("--screen-plot", *screen_plot_path, "The traces on the scene's screen (.png)");
  trace->add_option("--girdle-diameter-mm", *girdle, "Real size for a GemCad design (default 10)");
  trace->callback([=] {
    require_png("--plot", *plot_path);
    require_png("--screen-plot", *screen_plot_path);
    forward::AscOptions asc;
    if (*girdle > 0) asc.girdle_diameter_mm = *girdle;
    const forward::Stone stone = forward::read_stone_file(*stone_path, asc);
    const forward::Scene scene = forward::read_scene_file(*scene_path);
    forward::TraceOptions options;
    options.record_tree = !tree_path->empty();
    const forward::TraceResult result = forward::trace_scene(stone, scene, options);

    write_file_atomically(*out_path, dump_json(forward::traces_to_json(result, scene)));
    if (!tree_path->empty()) {
      const forward::BeamTree empty_tree;
      write_file_atomically(*tree_path,
                            dump_json(forward::tree_to_json(result.tree ? *result.tree : empty_tree,
                                                            result.facet_names)));
    }
    if (!plot_path->empty()) write_polar_plot_png(result, *plot_path);
    if (!screen_plot_path->empty()) write_screen_plot_png(result, scene.screen, *screen_plot_path);
    std::cerr << summary_text(result, scene.beams.size());
    std::cerr << "wrote " << *out_path << "\n";
  });
}

}  // namespace facetlab::cli
