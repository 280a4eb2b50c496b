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

bool has_fit_section(const std::string& path) {
  if (path.size() >= 4 && path.compare(path.size() - 4, 4, ".asc") == 0) return false;
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  return document.is_object() && document.contains("fit");
}

// The pose of photo `photo` (1-based) from a fitted stone's fit.poses.
forward::StonePose fitted_pose(const std::string& path, int photo) {
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  const JsonPlace root(path, document);
  forward::StonePose pose;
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

// A stone and the frame it is compared in: the rig frame when a pose places it there (a
// fitted stone's fit.poses, or a rig's stone_pose), else its own stone frame.
struct PlacedStone {
  forward::StonePose pose;  // identity in its own frame
  bool in_rig = false;
  std::string how;  // for the message
};

PlacedStone placed(const std::string& path, const std::string& rig, int photo) {
  PlacedStone s;
  if (!rig.empty()) {
    s.pose = rig::read_rig_file(rig).stone_pose;
    s.in_rig = true;
    s.how = "in the rig frame (placed by " + rig + "'s stone_pose)";
  } else if (has_fit_section(path)) {
    s.pose = fitted_pose(path, photo);
    s.in_rig = true;
    s.how = "in the rig frame (a fitted stone, placed by its fit.poses)";
  } else {
    s.how = "in its own stone frame (no fit section and no rig to place it)";
  }
  return s;
}

void run_compare(const CompareArguments& a) {
  forward::AscOptions asc;
  asc.girdle_diameter_mm = a.girdle_diameter_mm;
  const forward::Stone fitted = forward::read_stone_file(a.fitted, asc);
  const forward::Stone reference = forward::read_stone_file(a.reference, asc);
  const PlacedStone fit = placed(a.fitted, "", a.photo);
  const PlacedStone ref = placed(a.reference, a.reference_rig, a.photo);
  // A stone in the rig frame against one in its own frame differs by the whole seat pose,
  // not by what either stone is: refused.
  if (fit.in_rig != ref.in_rig)
    throw InputError("compare: " + a.fitted + " is " + fit.how + " but " + a.reference + " is " +
                     ref.how + ": give --reference-rig with the rig (or truth pose) that " +
                     "placed the reference, or compare two stones in the same frame");
  const inverse::StoneDifference d = inverse::compare_in_rig(fitted, fit.pose, reference, ref.pose);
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
                      "Rig whose stone_pose placed the reference (default: a fitted "
                      "reference's own fit.poses; a plain stone stays in its own frame, and "
                      "is then refused against a fitted stone)");
  command->add_option("--photo", a->photo, "Which photo's fitted pose to use (1-based)")
      ->capture_default_str()
      ->check(whole_number_between(1, 1000000));
  add_girdle_diameter_option(command, &a->girdle_diameter_mm);
  add_output_flags(command, &a->style);
  command->callback([a] { run_compare(*a); });
}

}  // namespace facetlab::cli
