#include "tools/compare_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "forward/stone_file.h"
#include "inverse/stone_comparison.h"
#include "rig/rig_json.h"
#include "tools/command_options.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::cli {
namespace {

struct CompareArguments {
  std::string fitted, reference, reference_rig;
  int photo = 1;
  double girdle_diameter_mm = forward::AscOptions{}.girdle_diameter_mm;
  OutputStyle style;
};

nlohmann::json difference_json(const inverse::StoneDifference& d) {
  nlohmann::json facets = nlohmann::json::array();
  for (const inverse::FacetDifference& f : d.facets)
    facets.push_back(
        {{"name", f.name}, {"normal_deg", f.normal_deg}, {"distance_mm", f.distance_mm}});
  return {{"facets", facets},
          {"worst_normal_deg", d.worst_normal_deg},
          {"rms_normal_deg", d.rms_normal_deg},
          {"worst_distance_mm", d.worst_distance_mm},
          {"unpaired", d.unpaired}};
}

// The pose of photo `photo` (1-based) from a fitted stone's fit.poses; identity for a stone
// without a fit section.
forward::StonePose fitted_pose(const std::string& path, int photo) {
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  const JsonPlace root(path, document);
  forward::StonePose pose;
  if (!root.has("fit")) return pose;
  const JsonPlace poses = root["fit"]["poses"];
  if (photo < 1 || static_cast<std::size_t>(photo) > poses.size())
    poses.fail("has no pose for photo " + std::to_string(photo));
  const JsonPlace p = poses[photo - 1];
  for (int row = 0; row < 3; ++row) {
    const std::vector<double> values = p["R"][row].numbers();
    if (values.size() != 3) p["R"][row].fail("must hold 3 numbers");
    for (int col = 0; col < 3; ++col) pose.rig_from_stone_rotation(row, col) = values[col];
  }
  pose.rig_from_stone_translation_mm = p["t"].vector3();
  return pose;
}

void run_compare(const CompareArguments& a) {
  forward::AscOptions asc;
  asc.girdle_diameter_mm = a.girdle_diameter_mm;
  const forward::Stone fitted = forward::read_stone_file(a.fitted, asc);
  const forward::Stone reference = forward::read_stone_file(a.reference, asc);
  const forward::StonePose fit_pose = fitted_pose(a.fitted, a.photo);
  const forward::StonePose reference_pose = a.reference_rig.empty()
                                                ? forward::StonePose{}
                                                : rig::read_rig_file(a.reference_rig).stone_pose;
  const inverse::StoneDifference d =
      inverse::compare_in_rig(fitted, fit_pose, reference, reference_pose);
  std::string text;
  char line[256];
  std::snprintf(line, sizeof line, "%-14s %12s %14s\n", "facet", "normal (deg)", "distance (um)");
  text += line;
  for (const inverse::FacetDifference& f : d.facets) {
    std::snprintf(line, sizeof line, "%-14s %12.4f %14.2f\n", f.name.c_str(), f.normal_deg,
                  1000.0 * f.distance_mm);
    text += line;
  }
  std::snprintf(line, sizeof line,
                "worst normal %.4f deg, rms %.4f deg; worst distance %.1f um (%zu facets)\n",
                d.worst_normal_deg, d.rms_normal_deg, 1000.0 * d.worst_distance_mm,
                d.facets.size());
  text += line;
  print_summary(a.style, text, difference_json(d));
  for (const std::string& name : d.unpaired)
    warn("facet '" + name + "' is in only one of the stones");
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "compare",
      "Compare a fitted stone with a reference, facet by facet, in the rig frame (normals in "
      "degrees, distances in micrometres)");
  auto a = std::make_shared<CompareArguments>();
  command->add_option("fitted", a->fitted, "Fitted stone (output of reconstruct) or any stone")
      ->required();
  command->add_option("reference", a->reference, "Reference stone, e.g. the truth of a render")
      ->required();
  command->add_option("--reference-rig", a->reference_rig,
                      "Rig whose stone_pose placed the reference (default: identity)");
  command->add_option("--photo", a->photo, "Which photo's fitted pose to use (1-based)")
      ->capture_default_str()
      ->check(whole_number_between(1, 1000000));
  add_girdle_diameter_option(command, &a->girdle_diameter_mm);
  add_output_flags(command, &a->style);
  command->callback([a] { run_compare(*a); });
}

}  // namespace facetlab::cli
