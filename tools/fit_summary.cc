#include "tools/fit_summary.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "tools/report_format.h"

namespace facetlab::inverse {
namespace {

using report::fixed;
using report::kNoNumber;
using report::plain;
using report::with_sigma;

// The facet with the largest |value| as `value_of` reads it, ignoring non-finite ones.
template <typename ValueOf>
const FacetDeviation* largest(const std::vector<FacetDeviation>& deviations, ValueOf value_of) {
  const FacetDeviation* best = nullptr;
  for (const FacetDeviation& d : deviations) {
    const double value = value_of(d);
    if (!std::isfinite(value)) continue;
    if (best == nullptr || std::abs(value) > std::abs(value_of(*best))) best = &d;
  }
  return best;
}

std::string ascii_with_sigma(double value, double sigma, int minimum_decimals) {
  return with_sigma(value, sigma, minimum_decimals, " +- ");
}

// fixed() marks non-finite numbers with an en dash; stdout stays ASCII.
std::string ascii(std::string text) {
  for (size_t at; (at = text.find(kNoNumber)) != std::string::npos;) text.replace(at, 3, "n/a");
  return text;
}

// With the cut model, its fitted values on one line: what a user of the cut model reads
// first ("cut: crown_angle_deg 40.30031 +- 0.00091, table_pct 50.0000 +- 0.6250 (held)").
std::string cut_values_line(const ReconstructResult& result) {
  std::string line;
  for (const FittedParameter& p : result.parameters) {
    if (p.name.rfind("cut.", 0) != 0) continue;
    line += (line.empty() ? "cut: " : ", ") + plain(p.name.substr(4)) + " " +
            ascii_with_sigma(p.value, p.sigma, 4) + (p.determined ? "" : " (held)");
  }
  return line.empty() ? line : line + "\n";
}

// With the laser's tilt fitted, every photo's on one line
// ("laser tilt (deg): photo_1 x 0.2558 +- 0.0143, y -0.1756 +- 0.0131").
std::string laser_tilts_line(const ReconstructResult& result) {
  const std::string marker = ".laser_tilt_";
  std::string line;
  for (const FittedParameter& p : result.parameters) {
    const std::size_t at = p.name.find(marker);
    if (at == std::string::npos) continue;
    const std::string axis = p.name.substr(at + marker.size(), 1);
    line += line.empty() ? "laser tilt (deg): " : ", ";
    if (axis == "x") line += plain(p.name.substr(0, at)) + " ";
    line +=
        plain(axis) + " " + ascii_with_sigma(p.value, p.sigma, 4) + (p.determined ? "" : " (held)");
  }
  return line.empty() ? line : line + "\n";
}

// "prefix: a, b, c" with the first eight items and "and N more" for the rest, ended by a
// newline; empty for no items (the summary then has no such line).
std::string listed_line(const std::string& prefix, const std::vector<std::string>& items) {
  constexpr std::size_t kListed = 8;
  if (items.empty()) return "";
  std::string line = prefix;
  for (std::size_t i = 0; i < std::min(items.size(), kListed); ++i)
    line += (i == 0 ? "" : ", ") + items[i];
  if (items.size() > kListed) line += " and " + std::to_string(items.size() - kListed) + " more";
  return line + "\n";
}

// The facets resting on fewer than kFewTraces matched traces, in the stone's facet order
// ("few traces (< 3, a wrong match would go unseen): upper_girdle_2 0, star_5 2").
std::string few_traces_line(const ReconstructResult& result) {
  std::vector<std::string> few;
  for (const FacetDeviation& d : result.deviations)
    if (d.matched_traces < kFewTraces)
      few.push_back(plain(d.name) + " " + std::to_string(d.matched_traces));
  return listed_line(
      "few traces (< " + std::to_string(kFewTraces) + ", a wrong match would go unseen): ", few);
}

// The facet normals held at the CAD because the photos do not determine them, in the
// stone's facet order ("normals held at the CAD (not determined by the photos; photos of
// the stone turned on its seat may determine them): upper_girdle_2, upper_girdle_7"). On a
// brilliant 0.4 deg off, one photo leaves 2-4 upper girdle facets so, three photos none
// (docs/reconstruction.md).
std::string held_normals_line(const ReconstructResult& result) {
  const std::string suffix = ".slope_dev_deg";
  std::vector<std::string> held;
  for (const FittedParameter& p : result.parameters) {
    const bool is_slope = p.name.size() > suffix.size() &&
                          p.name.compare(p.name.size() - suffix.size(), suffix.size(), suffix) == 0;
    if (!p.determined && is_slope)
      held.push_back(plain(p.name.substr(0, p.name.size() - suffix.size())));
  }
  return listed_line(
      "normals held at the CAD (not determined by the photos; photos of the "
      "stone turned on its seat may determine them): ",
      held);
}

// "status: ok", or "status: unreliable" and one indented line per reason.
std::string status_lines(const ReconstructResult& result) {
  std::string out = "status: " + result.status + "\n";
  for (const std::string& reason : result.status_reasons) out += "  " + reason + "\n";
  return out;
}

}  // namespace

std::string format_fit_summary(const ReconstructResult& result) {
  int determined = 0;
  for (const FittedParameter& parameter : result.parameters) determined += parameter.determined;
  std::string out = status_lines(result);
  // A fit that matched nothing has no residuals to show: no rms, not a zero one.
  out += result.matched > 0 ? "rms " + fixed(result.rms_cad_px, 3) + " px (CAD) -> " +
                                  fixed(result.rms_px, 3) + " px (fitted), "
                            : std::string("no rms (nothing matched), ");
  out += std::to_string(result.matched) + " traces matched, unmatched " +
         std::to_string(result.unmatched_predicted) + " predicted and " +
         std::to_string(result.unmatched_detected) + " detected\n";
  out += std::to_string(result.rounds) + " rounds, " + std::to_string(result.solver_iterations) +
         " solver iterations, " + fixed(result.time_s, 2) + " s; " + std::to_string(determined) +
         " of " + std::to_string(result.parameters.size()) + " parameters determined\n";
  out += cut_values_line(result);
  out += laser_tilts_line(result);
  out += few_traces_line(result);
  out += held_normals_line(result);
  const FacetDeviation* normal =
      largest(result.deviations, [](const FacetDeviation& d) { return d.normal_deg; });
  const FacetDeviation* distance =
      largest(result.deviations, [](const FacetDeviation& d) { return d.distance_mm; });
  if (normal == nullptr && distance == nullptr) return ascii(out + "no facet deviations\n");
  if (normal != nullptr) {
    out += "largest normal deviation: " + plain(normal->name) + " " +
           ascii_with_sigma(normal->normal_deg, normal->normal_sigma_deg, 4) + " deg\n";
  }
  if (distance != nullptr) {
    out += "largest distance deviation: " + plain(distance->name) + " " +
           ascii_with_sigma(distance->distance_mm, distance->distance_sigma_mm, 4) + " mm\n";
  }
  return ascii(out);
}

}  // namespace facetlab::inverse
