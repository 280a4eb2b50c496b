#include "tools/stone_command.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "forward/cuts.h"
#include "forward/gear_tiers.h"
#include "forward/gemcad_asc.h"
#include "forward/mesh_export.h"
#include "forward/stone_file.h"
#include "forward/stone_geometry.h"
#include "forward/stone_json.h"
#include "forward/stone_summary.h"
#include "forward/svg_drawing.h"
#include "tools/command_options.h"
#include "tools/command_provenance.h"
#include "tools/facet_table.h"
#include "tools/stone_proportions.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/provenance.h"

namespace facetlab::cli {
namespace {

using forward::Stone;

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

std::string join_names(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string tier_list(const std::vector<forward::TierAngle>& tiers) {
  if (tiers.empty()) return "none";
  std::string out;
  for (const auto& t : tiers) {
    out += (out.empty() ? "" : ", ") + t.group + " " + fixed(t.angle_deg, 3) + " (x" +
           std::to_string(t.count) + ")";
  }
  return out;
}

std::string summary_text(const Stone& stone, const forward::StoneSummary& s) {
  std::ostringstream out;
  out << "facets: " << s.facet_count << "\n";
  out << "name: " << (stone.name.empty() ? "(unnamed)" : stone.name) << "\n";
  out << "groups:";
  for (const auto& [group, count] : s.group_counts) out << " " << group << " " << count << ";";
  out << "\n";
  out << "volume_mm3: " << fixed(s.volume_mm3, 6) << "\n";
  out << "surface_area_mm2: " << fixed(s.surface_area_mm2, 6) << "\n";
  out << "girdle_diameter_mm: " << fixed(s.girdle_diameter_mm, 6) << "\n";
  out << "height_mm: " << fixed(s.height_mm, 6) << "\n";
  out << "crown_angles_deg: " << tier_list(s.crown_angles) << "\n";
  out << "pavilion_angles_deg: " << tier_list(s.pavilion_angles) << "\n";
  out << "material: " << (stone.material.name.empty() ? "custom" : stone.material.name)
      << ", n(589.3 nm) = " << fixed(stone.material.index_at(forward::kSodiumDWavelengthNm), 5)
      << ", absorption(589.3 nm) = "
      << stone.material.absorption_per_mm_at(forward::kSodiumDWavelengthNm) << " /mm\n";
  if (stone.cut) out << "cut: " << stone.cut->type << "\n";
  out << "redundant_facets: " << join_names(s.redundant_facets) << "\n";
  out << "tiny_facets: " << join_names(s.tiny_facets) << "\n";
  return out.str();
}

nlohmann::json summary_json(const forward::StoneSummary& s) {
  auto tiers = [](const std::vector<forward::TierAngle>& list) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& t : list)
      out.push_back({{"group", t.group}, {"angle_deg", t.angle_deg}, {"count", t.count}});
    return out;
  };
  return {{"facet_count", s.facet_count},
          {"groups", s.group_counts},
          {"volume_mm3", s.volume_mm3},
          {"surface_area_mm2", s.surface_area_mm2},
          {"girdle_diameter_mm", s.girdle_diameter_mm},
          {"height_mm", s.height_mm},
          {"crown_angles", tiers(s.crown_angles)},
          {"pavilion_angles", tiers(s.pavilion_angles)},
          {"redundant_facets", s.redundant_facets},
          {"tiny_facets", s.tiny_facets}};
}

// Refused before any work: an extension write_stone_as cannot write, or a missing folder.
void check_stone_output(const std::string& out_path) {
  const std::string ext = lower_extension(out_path);
  if (ext != ".json" && ext != ".asc" && ext != ".obj" && ext != ".ply" && ext != ".svg") {
    throw InputError(
        located(out_path, "",
                "unknown output extension '" + ext + "' (use .json, .asc, .obj, .ply or .svg)"));
  }
  check_output_file("--out", out_path);
}

// Writes the stone in the format OUT's extension names (.asc on an index gear of `gear`
// teeth); a JSON carries `provenance`.
void write_stone_as(const Stone& stone, const std::string& out_path,
                    const nlohmann::json& provenance, int gear = 96) {
  const std::string ext = lower_extension(out_path);
  if (ext == ".json") {
    write_file_atomically(out_path,
                          dump_json(with_provenance(forward::stone_to_json(stone), provenance)));
    return;
  }
  const forward::StoneGeometry geometry = forward::compute_geometry(stone.facets, out_path);
  if (ext == ".obj") {
    write_file_atomically(out_path, forward::format_obj(stone, geometry));
  } else if (ext == ".ply") {
    write_file_atomically(out_path, forward::format_ply(stone, geometry));
  } else if (ext == ".svg") {
    write_file_atomically(out_path, forward::format_svg_drawing(stone, geometry));
  } else if (ext == ".asc") {
    forward::AscWriteOptions options;
    options.gear = gear;
    write_file_atomically(out_path, forward::format_gemcad_asc(stone, geometry, out_path, options));
  } else {
    throw InputError(
        located(out_path, "",
                "unknown output extension '" + ext + "' (use .json, .asc, .obj, .ply or .svg)"));
  }
}

forward::AscOptions asc_options(double girdle_diameter_mm) {
  forward::AscOptions options;
  options.girdle_diameter_mm = girdle_diameter_mm;
  return options;
}

// "wrote OUT (N facets)" and its JSON form, the summary of the commands that write a stone.
void print_written(const OutputStyle& style, const std::string& out_path, const Stone& stone) {
  print_summary(style,
                "wrote " + out_path + " (" + std::to_string(stone.facets.size()) + " facets)\n",
                {{"output", out_path}, {"facet_count", stone.facets.size()}});
}

std::map<std::string, double> parse_assignments(const std::vector<std::string>& assignments) {
  std::map<std::string, double> values;
  for (const auto& a : assignments) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError(located("--set", a, "expected NAME=VALUE"));
    }
    const std::string value_text = a.substr(eq + 1);
    char* end = nullptr;
    const double value = std::strtod(value_text.c_str(), &end);
    if (value_text.empty() || *end != '\0' || !std::isfinite(value)) {
      throw InputError(located("--set", a, "value is not a finite number"));
    }
    values[a.substr(0, eq)] = value;
  }
  return values;
}

std::string catalogue_text() {
  std::ostringstream out;
  for (const auto& cut : forward::cut_catalogue()) {
    out << cut.type << ": " << cut.description << "\n";
    for (const auto& p : cut.parameters) {
      out << "  " << p.name << " = " << p.default_value << " " << p.unit << "  " << p.meaning
          << "\n";
    }
  }
  return out.str();
}

// `refractive_index` 0: not given (--material's, or crown glass).
forward::Material material_from_flags(const std::string& name, double refractive_index,
                                      double absorption_per_mm) {
  forward::Material material;
  if (!name.empty()) {
    auto known = forward::named_material(name);
    if (!known) {
      throw InputError(
          located("--material", name,
                  "unknown material (known: " + join_names(forward::named_material_names()) + ")"));
    }
    material = *known;
  }
  if (refractive_index > 0) {
    material.name = "";
    material.refractive_index = {};
    material.refractive_index.constant = refractive_index;
  }
  material.absorption.constant_per_mm = absorption_per_mm;
  forward::validate_material(material, "material flags: ");
  return material;
}

void add_make(CLI::App& stone) {
  auto* make = stone.add_subcommand("make", "Build a stone from a parametric cut and write it");
  auto type = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto material = std::make_shared<std::string>("crown_glass");
  auto n = std::make_shared<double>(0.0);
  auto absorption = std::make_shared<double>(0.0);
  auto list = std::make_shared<bool>(false);
  auto style = std::make_shared<OutputStyle>();
  make->add_option("type", *type,
                   "Cut: chaton, round_brilliant, square, flat_square, flat_circle, prism");
  make->add_option("--out,-o", *out, "Output file: .json, .obj, .ply or .svg");
  make->add_option("--set", *sets, "Cut parameter NAME=VALUE (repeatable); see --list");
  CLI::Option* material_option =
      make->add_option("--material", *material, "Material from the table (docs/materials.md)")
          ->capture_default_str();
  make->add_option("--refractive-index", *n, "Constant refractive index instead of --material")
      ->check(number_between(1.0, 10.0))
      ->excludes(material_option);
  make->add_option("--absorption-per-mm", *absorption, "Absorption coefficient, 1/mm")
      ->capture_default_str()
      ->check(non_negative_number());
  make->add_flag("--list", *list, "List the cuts and their parameters with defaults");
  add_output_flags(make, style.get());
  make->callback([=] {
    if (*list) {
      std::cout << catalogue_text();
      return;
    }
    if (type->empty()) throw CLI::RequiredError("type (or --list)");
    if (out->empty()) throw CLI::RequiredError("--out");
    check_stone_output(*out);
    const Stone made = forward::make_cut(*type, parse_assignments(*sets),
                                         material_from_flags(*material, *n, *absorption));
    forward::compute_geometry(made.facets, "cut " + *type);
    write_stone_as(made, *out, command_provenance(*make, {}));
    print_written(*style, *out, made);
  });
}

void add_show(CLI::App& stone) {
  auto* show = stone.add_subcommand("show", "Print a stone's facet count, groups, size and angles");
  auto file = std::make_shared<std::string>();
  auto girdle = std::make_shared<double>(forward::AscOptions{}.girdle_diameter_mm);
  auto style = std::make_shared<OutputStyle>();
  show->add_option("file", *file, "Stone JSON or GemCad .asc")->required();
  add_girdle_diameter_option(show, girdle.get());
  add_output_flags(show, style.get());
  auto gear = std::make_shared<int>(96);
  auto tolerances = std::make_shared<std::string>();
  show->add_option("--gear", *gear, "Index gear of the facet table (teeth)")
      ->capture_default_str()
      ->check(whole_number_between(1, 100000));
  show->add_option("--tolerances", *tolerances,
                   "Tolerance file: pass/fail of each proportion (docs/proportions.md)");
  show->callback([=] {
    const Stone s = forward::read_stone_file(*file, asc_options(*girdle));
    const forward::StoneGeometry geometry = forward::compute_geometry(s.facets, *file);
    const auto summary = forward::summarize_stone(s, geometry);
    forward::GearTierOptions tier_options;
    tier_options.gear = *gear;
    const auto tiers = forward::gear_tiers(s, tier_options, "--gear " + std::to_string(*gear));
    const StoneProportionsReport proportions =
        stone_proportions_report(s, geometry, *file, *tolerances);
    if (style->json) {
      nlohmann::json document = summary_json(summary);
      document["facet_table"] = facet_table_json(tiers, *gear);
      document["proportions"] = proportions.json;
      std::cout << dump_json(document);
    } else {
      std::cout << summary_text(s, summary) << facet_table_text(tiers, *gear) << proportions.text;
    }
  });
}

void add_convert(CLI::App& stone) {
  auto* convert = stone.add_subcommand(
      "convert", "Convert a stone between .json/.asc and .json/.asc/.obj/.ply/.svg");
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto girdle = std::make_shared<double>(forward::AscOptions{}.girdle_diameter_mm);
  auto style = std::make_shared<OutputStyle>();
  convert->add_option("in", *in, "Stone JSON or GemCad .asc")->required();
  // OUT as the second word or as -o/--out, like every command that writes a file.
  CLI::Option* out_word =
      convert->add_option("out", *out, "Output: .json, .asc, .obj, .ply or .svg");
  convert->add_option("--out,-o", *out, "Output: .json, .asc, .obj, .ply or .svg (instead of OUT)")
      ->excludes(out_word);
  add_girdle_diameter_option(convert, girdle.get());
  auto gear = std::make_shared<int>(96);
  convert->add_option("--gear", *gear, "Index gear (teeth) of a written .asc")
      ->capture_default_str()
      ->check(whole_number_between(1, 100000));
  add_output_flags(convert, style.get());
  convert->callback([=] {
    if (out->empty()) throw CLI::RequiredError("out (or --out)");
    check_stone_output(*out);
    const Stone converted = forward::read_stone_file(*in, asc_options(*girdle));
    write_stone_as(converted, *out, command_provenance(*convert, {*in}), *gear);
    print_written(*style, *out, converted);
  });
}

void add_draw(CLI::App& stone) {
  auto* draw = stone.add_subcommand("draw", "Draw a stone's top and side views as SVG");
  auto file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto girdle = std::make_shared<double>(forward::AscOptions{}.girdle_diameter_mm);
  auto width = std::make_shared<double>(900.0);
  auto style = std::make_shared<OutputStyle>();
  draw->add_option("file", *file, "Stone JSON or GemCad .asc")->required();
  draw->add_option("--out,-o", *out, "Output .svg")->required();
  add_girdle_diameter_option(draw, girdle.get());
  draw->add_option("--width-px", *width, "Drawing width in pixels")
      ->capture_default_str()
      ->check(number_between(50, 20000));
  add_output_flags(draw, style.get());
  draw->callback([=] {
    if (lower_extension(*out) != ".svg") throw InputError(located(*out, "", "draw writes .svg"));
    check_output_file("--out", *out);
    const Stone s = forward::read_stone_file(*file, asc_options(*girdle));
    forward::SvgOptions options;
    options.width_px = *width;
    write_file_atomically(
        *out, forward::format_svg_drawing(s, forward::compute_geometry(s.facets, *file), options));
    print_written(*style, *out, s);
  });
}

}  // namespace

void add_stone_command(CLI::App& app) {
  auto* stone = app.add_subcommand("stone", "Make, inspect, convert and draw stones");
  stone->require_subcommand(1);
  add_make(*stone);
  add_show(*stone);
  add_convert(*stone);
  add_draw(*stone);
}

}  // namespace facetlab::cli
