#include "tools/stone_proportions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "forward/stone_geometry.h"
#include "inverse/fit_results.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/math.h"

namespace facetlab::cli {
namespace {

using forward::kProportionCount;
using Values = std::array<double, kProportionCount>;

constexpr double kAngleStepDeg = 1e-4;    // central-difference steps: far above the geometry's
constexpr double kDistanceStepMm = 1e-5;  // rounding, far below any fit's sigma

// Sigma of a parameter entry; NaN for null.
double sigma_of(const JsonPlace& entry) {
  if (!entry.has("sigma") || entry["sigma"].value().is_null()) return NAN;
  return entry["sigma"].number();
}

// Proportions of the stone with facet f changed by `change`.
template <typename Change>
Values perturbed(const forward::Stone& stone, int f, Change change, const std::string& source) {
  forward::Stone copy = stone;
  change(copy.facets[f]);
  const forward::StoneGeometry geometry = forward::compute_geometry(copy.facets, source);
  return forward::proportion_values(forward::measure_proportions(copy, geometry, source));
}

// Adds (d value / d parameter * sigma)^2 for one facet parameter, by central differences.
template <typename Change>
void add_variance(const forward::Stone& stone, int f, double step, double sigma, Change change,
                  const std::string& source, Values& variance) {
  if (sigma == 0.0) return;  // an exactly known parameter adds nothing (and costs two solids)
  const Values up = perturbed(
      stone, f, [&](forward::Facet& facet) { change(facet, step); }, source);
  const Values down = perturbed(
      stone, f, [&](forward::Facet& facet) { change(facet, -step); }, source);
  for (int k = 0; k < kProportionCount; ++k) {
    const double slope = (up[k] - down[k]) / (2.0 * step);
    if (slope != 0.0) variance[k] += slope * slope * sigma * sigma;  // NaN sigma taints it
  }
}

// The cut parameter that is the proportion itself, if any.
const char* cut_parameter_for(const std::string& proportion) {
  static const std::map<std::string, const char*> kSame = {
      {"crown_angle_deg", "cut.crown_angle_deg"},
      {"pavilion_angle_deg", "cut.pavilion_angle_deg"},
      {"table_pct", "cut.table_pct"},
      {"girdle_pct", "cut.girdle_thickness_pct"},
      {"girdle_diameter_mm", "cut.girdle_diameter_mm"}};
  const auto found = kSame.find(proportion);
  return found == kSame.end() ? nullptr : found->second;
}

std::string number_text(double value, int digits) {
  if (!std::isfinite(value)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

int digits_for(const std::string& proportion) {
  return proportion == "girdle_diameter_mm"
             ? 4
             : (proportion.find("_deg") != std::string::npos ? 3 : 2);
}

}  // namespace

std::optional<FitSigmas> read_fit_sigmas(const std::string& path, const forward::Stone& stone) {
  if (path.size() >= 4 && path.substr(path.size() - 4) == ".asc") return std::nullopt;
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  const JsonPlace root(path, document);
  if (!root.has("fit") || !root["fit"].has("parameters")) return std::nullopt;
  const JsonPlace parameters = root["fit"]["parameters"];
  parameters.require_array();
  std::map<std::string, double> by_name;
  FitSigmas sigmas;
  for (size_t i = 0; i < parameters.size(); ++i) {
    const std::string name = parameters[i]["name"].string();
    const double sigma = sigma_of(parameters[i]);
    by_name[name] = sigma;
    if (name.rfind("cut.", 0) == 0) sigmas.cut.emplace_back(name, sigma);
  }
  const auto lookup = [&](const std::string& name) {
    const auto found = by_name.find(name);
    return found == by_name.end() ? NAN : found->second;
  };
  for (const forward::Facet& facet : stone.facets) {
    sigmas.facet.push_back({lookup(facet.name + ".slope_dev_deg"),
                            lookup(facet.name + ".azimuth_dev_deg"),
                            lookup(facet.name + ".distance_mm")});
  }
  return sigmas;
}

Values proportion_sigmas(const forward::Stone& stone, const FitSigmas& sigmas,
                         const std::string& source) {
  Values variance{};
  for (size_t f = 0; f < stone.facets.size(); ++f) {
    const inverse::TangentBasis basis = inverse::cad_tangent_basis(stone.facets[f].normal_in_stone);
    // The fit's slope and azimuth deviations turn the normal toward these tangents.
    const auto turn = [](const Eigen::Vector3d& tangent) {
      return [tangent](forward::Facet& facet, double step_deg) {
        const double a = step_deg * kRadPerDeg;
        facet.normal_in_stone =
            (std::cos(a) * facet.normal_in_stone + std::sin(a) * tangent).normalized();
      };
    };
    const auto& s = sigmas.facet[f];
    const int i = static_cast<int>(f);
    add_variance(stone, i, kAngleStepDeg, s[0], turn(basis.slope), source, variance);
    add_variance(stone, i, kAngleStepDeg, s[1], turn(basis.azimuth), source, variance);
    add_variance(
        stone, i, kDistanceStepMm, s[2],
        [](forward::Facet& facet, double step) { facet.distance_mm += step; }, source, variance);
  }
  Values sigma{};
  for (int k = 0; k < kProportionCount; ++k) {
    sigma[k] = std::sqrt(variance[k]);
    const char* same = cut_parameter_for(forward::proportion_names()[k]);
    for (const auto& [name, cut_sigma] : sigmas.cut) {
      if (same && name == same) sigma[k] = cut_sigma;
    }
  }
  return sigma;
}

Tolerances read_tolerances(const std::string& path) {
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  const JsonPlace root(path, document);
  root.require_object();
  if (root["format"].string() != "facetlab.tolerances/1") {
    root["format"].fail("expected \"facetlab.tolerances/1\"");
  }
  Tolerances tolerances;
  if (root.has("name")) tolerances.name = root["name"].string();
  const JsonPlace limits = root["proportions"];
  limits.require_object();
  const auto& names = forward::proportion_names();
  for (const auto& [key, value] : limits.value().items()) {
    const JsonPlace entry = limits[key];
    if (std::find(names.begin(), names.end(), key) == names.end()) {
      entry.fail(
          "unknown proportion (known: crown_angle_deg, pavilion_angle_deg, table_pct, "
          "crown_height_pct, girdle_pct, pavilion_depth_pct, total_depth_pct, "
          "girdle_diameter_mm)");
    }
    entry.require_object();
    ToleranceLimit limit;
    limit.proportion = key;
    if (entry.has("min")) limit.min = entry["min"].number();
    if (entry.has("max")) limit.max = entry["max"].number();
    if (!entry.has("min") && !entry.has("max")) entry.fail("expected \"min\", \"max\" or both");
    if (!(limit.min <= limit.max)) entry.fail("\"min\" must not exceed \"max\"");
    tolerances.limits.push_back(limit);
  }
  return tolerances;
}

std::vector<ProportionRow> proportion_rows(const forward::Proportions& proportions,
                                           const std::optional<Values>& sigmas,
                                           const std::optional<Tolerances>& tolerances) {
  std::vector<ProportionRow> rows;
  const Values values = forward::proportion_values(proportions);
  for (int k = 0; k < kProportionCount; ++k) {
    ProportionRow row;
    row.name = forward::proportion_names()[k];
    row.value = values[k];
    if (sigmas) row.sigma = (*sigmas)[k];
    if (tolerances) {
      for (const ToleranceLimit& limit : tolerances->limits) {
        if (limit.proportion == row.name) row.limit = limit;
      }
    }
    if (row.limit) {
      row.pass = row.value >= row.limit->min && row.value <= row.limit->max;
      const double margin = std::min(row.value - row.limit->min, row.limit->max - row.value);
      row.margin_sigma = margin / row.sigma;
    }
    rows.push_back(row);
  }
  return rows;
}

std::string proportions_text(const forward::Proportions& proportions,
                             const std::vector<ProportionRow>& rows,
                             const std::optional<Tolerances>& tolerances) {
  std::ostringstream out;
  out << "proportions (per cent of the girdle diameter; angles from the girdle plane):\n";
  for (const ProportionRow& row : rows) {
    const int digits = digits_for(row.name);
    char line[160];
    std::snprintf(line, sizeof line, "  %-20s %10s", row.name.c_str(),
                  number_text(row.value, digits).c_str());
    out << line;
    if (std::isfinite(row.sigma)) out << " +- " << number_text(row.sigma, digits);
    if (row.limit) {
      out << "  [" << number_text(row.limit->min, digits) << ", "
          << number_text(row.limit->max, digits) << "] " << (row.pass ? "pass" : "FAIL");
      if (std::isfinite(row.margin_sigma) && std::abs(row.margin_sigma) < 2.0) {
        out << " (within 2 sigma of the limit)";
      }
    }
    out << "\n";
  }
  out << "  crown mains: " << proportions.crown_mains.size()
      << ", pavilion mains: " << proportions.pavilion_mains.size() << "\n";
  if (tolerances) {
    int failed = 0;
    for (const ProportionRow& row : rows) failed += row.limit && !row.pass;
    out << "tolerances" << (tolerances->name.empty() ? "" : " '" + tolerances->name + "'") << ": "
        << (failed == 0 ? "all pass" : std::to_string(failed) + " fail") << "\n";
  }
  return out.str();
}

nlohmann::json proportions_json(const forward::Proportions& proportions,
                                const std::vector<ProportionRow>& rows,
                                const std::optional<Tolerances>& tolerances) {
  nlohmann::json out = nlohmann::json::object();
  for (const ProportionRow& row : rows) {
    nlohmann::json entry = {{"value", number_or_null(row.value)},
                            {"sigma", number_or_null(row.sigma)}};
    if (row.limit) {
      entry["min"] = number_or_null(row.limit->min);
      entry["max"] = number_or_null(row.limit->max);
      entry["pass"] = row.pass;
      entry["margin_sigma"] = number_or_null(row.margin_sigma);
    }
    out[row.name] = entry;
  }
  out["crown_mains"] = proportions.crown_mains;
  out["pavilion_mains"] = proportions.pavilion_mains;
  if (tolerances) {
    bool all = true;
    for (const ProportionRow& row : rows) all = all && (!row.limit || row.pass);
    out["tolerances"] = {{"name", tolerances->name}, {"pass", all}};
  }
  return out;
}

StoneProportionsReport stone_proportions_report(const forward::Stone& stone,
                                                const forward::StoneGeometry& geometry,
                                                const std::string& file,
                                                const std::string& tolerances_path) {
  std::optional<Tolerances> tolerances;
  if (!tolerances_path.empty()) tolerances = read_tolerances(tolerances_path);
  forward::Proportions proportions;
  try {
    proportions = forward::measure_proportions(stone, geometry, file);
  } catch (const InputError& e) {
    if (tolerances) throw;
    return {std::string("proportions: none (") + e.what() + ")\n", nullptr};
  }
  std::optional<Values> sigmas;
  if (const std::optional<FitSigmas> fit = read_fit_sigmas(file, stone)) {
    sigmas = proportion_sigmas(stone, *fit, file);
  }
  const std::vector<ProportionRow> rows = proportion_rows(proportions, sigmas, tolerances);
  return {proportions_text(proportions, rows, tolerances),
          proportions_json(proportions, rows, tolerances)};
}

}  // namespace facetlab::cli
