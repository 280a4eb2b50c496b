#pragma once

// Proportions of a stone with, for a fitted stone, their standard deviations, and the
// pass/fail verdict against a tolerance file (docs/proportions.md, docs/formats.md).

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "forward/proportions.h"
#include "forward/stone_geometry.h"

namespace facetlab::cli {

// The facet sigmas a fitted stone's `fit.parameters` carry, and the cut's own values.
struct FitSigmas {
  // Per facet, in the stone's order: slope and azimuth of the normal (deg), distance (mm).
  // NaN where the file gives none (null, or no entry).
  std::vector<std::array<double, 3>> facet;
  // `cut.<name>` entries of a fit with the cut model: name -> sigma in the cut's unit.
  std::vector<std::pair<std::string, double>> cut;
};

// The fit's sigmas, or nothing when `path` is not a fitted stone (no `fit.parameters`).
std::optional<FitSigmas> read_fit_sigmas(const std::string& path, const forward::Stone& stone);

// Sigma of each proportion (proportion_names() order): first-order propagation of the facet
// sigmas, taken as independent, by central differences of measure_proportions; where the fit
// used the cut model and the cut has the proportion as a parameter, the cut's own sigma.
std::array<double, forward::kProportionCount> proportion_sigmas(const forward::Stone& stone,
                                                                const FitSigmas& sigmas,
                                                                const std::string& source);

struct ToleranceLimit {
  std::string proportion;  // one of proportion_names()
  double min = -INFINITY, max = INFINITY;
};

struct Tolerances {
  std::string name;
  std::vector<ToleranceLimit> limits;
};

// Reads a facetlab.tolerances/1 file; bad input throws InputError naming file and key.
Tolerances read_tolerances(const std::string& path);

struct ProportionRow {
  std::string name;
  double value = 0.0;
  double sigma = NAN;  // NaN for a CAD stone
  std::optional<ToleranceLimit> limit;
  bool pass = true;           // min <= value <= max
  double margin_sigma = NAN;  // distance to the nearer limit in sigmas, < 0 outside
};

std::vector<ProportionRow> proportion_rows(
    const forward::Proportions& proportions,
    const std::optional<std::array<double, forward::kProportionCount>>& sigmas,
    const std::optional<Tolerances>& tolerances);

std::string proportions_text(const forward::Proportions& proportions,
                             const std::vector<ProportionRow>& rows,
                             const std::optional<Tolerances>& tolerances);
nlohmann::json proportions_json(const forward::Proportions& proportions,
                                const std::vector<ProportionRow>& rows,
                                const std::optional<Tolerances>& tolerances);

// What `stone show` prints: the proportions (with sigmas when `file` is a fitted stone, and
// verdicts when tolerances_path is not empty). A stone without crown and pavilion gets a line
// saying so, unless tolerances were asked for: then the InputError escapes.
struct StoneProportionsReport {
  std::string text;
  nlohmann::json json;
};
StoneProportionsReport stone_proportions_report(const forward::Stone& stone,
                                                const forward::StoneGeometry& geometry,
                                                const std::string& file,
                                                const std::string& tolerances_path);

}  // namespace facetlab::cli
