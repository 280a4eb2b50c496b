#include "tools/report_html.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tools/report_format.h"
#include "tools/report_plots.h"

namespace facetlab::inverse {
namespace {

using report::beyond_3_sigma;
using report::decimals_for_sigma;
using report::escaped;
using report::Extent;
using report::finite_residuals;
using report::fixed;
using report::with_sigma;

std::string summary_row(const std::string& label, const std::string& value_html) {
  return "<tr><th>" + escaped(label) + "</th><td>" + value_html + "</td></tr>\n";
}

std::string summary_html(const ReconstructResult& result) {
  int determined = 0;
  for (const FittedParameter& parameter : result.parameters) determined += parameter.determined;
  int significant = 0;
  for (const FacetDeviation& d : result.deviations) {
    significant += beyond_3_sigma(d.normal_deg, d.normal_sigma_deg) ||
                   beyond_3_sigma(d.distance_mm, d.distance_sigma_mm);
  }
  std::string out = "<section id=\"summary\">\n<h2>Summary</h2>\n<table class=\"summary\">\n";
  out += summary_row("RMS residual", result.matched > 0
                                         ? fixed(result.rms_cad_px, 3) + " px (CAD) \u2192 " +
                                               fixed(result.rms_px, 3) + " px (fitted)"
                                         : std::string("none: nothing matched"));
  const ChiSquareCheck& check = result.chi_square;
  if (check.dof > 0)
    out +=
        summary_row("\u03c7\u00b2 / dof",
                    fixed(check.chi2 / check.dof, 2) + " (" + std::to_string(check.dof) + " dof; " +
                        (check.passed ? std::string("passed")
                                      : "sigmas inflated \u00d7" + fixed(check.sigma_scale, 2)) +
                        ")");
  out += summary_row("matched traces", std::to_string(result.matched) + " in " +
                                           std::to_string(result.photos.size()) + " photo(s)");
  out += summary_row("unmatched", std::to_string(result.unmatched_predicted) + " predicted, " +
                                      std::to_string(result.unmatched_detected) + " detected");
  out +=
      summary_row("rounds", std::to_string(result.rounds) + " (" +
                                std::to_string(result.solver_iterations) + " solver iterations)");
  out += summary_row("time", fixed(result.time_s, 2) + " s");
  out += summary_row("parameters", std::to_string(determined) + " determined by the photos, " +
                                       std::to_string(result.parameters.size() - determined) +
                                       " held at the CAD prior");
  out += summary_row(
      "differences from the CAD",
      report::cad_difference_html(significant, static_cast<int>(result.deviations.size())));
  return out + "</table>\n</section>\n";
}

// The fit's status first: a fit that is not to be trusted says so, and why, in red.
std::string status_html(const ReconstructResult& result) {
  const char* kind = result.ok() ? "status-ok" : "status-unreliable";
  std::string out = std::string("<section id=\"status\" class=\"") + kind +
                    "\">\n<h2>Status: " + escaped(result.status) + "</h2>\n";
  if (result.ok())
    return out + "<p>The residuals agree with the detections' noise and every check passed.</p>\n" +
           "</section>\n";
  out += "<p>Do not use this fit as a measurement:</p>\n<ul id=\"status-reasons\">\n";
  for (const std::string& reason : result.status_reasons)
    out += "<li>" + escaped(reason) + "</li>\n";
  return out + "</ul>\n</section>\n";
}

std::string photos_html(const ReconstructResult& result,
                        const std::vector<std::string>& backgrounds) {
  std::string out = "<section id=\"photos\">\n<h2>Traces in the photos</h2>\n";
  if (result.photos.empty()) return out + "<p>No photos.</p>\n</section>\n";
  const double rms_px = report::residual_rms_px(result);
  for (size_t i = 0; i < result.photos.size(); ++i) {
    const PhotoTraces& photo = result.photos[i];
    const bool sized = photo.image_width_px > 0 && photo.image_height_px > 0;
    const Extent extent = report::overlay_extent(result, static_cast<int>(i));
    const double magnification =
        overlay_residual_magnification(rms_px, std::max(extent.width, extent.height));
    report::OverlayLayers layers;
    if (i < backgrounds.size()) layers.background_uri = backgrounds[i];
    layers.background_id = "photo-" + std::to_string(i + 1);
    const std::optional<Extent> crowded =
        report::crowded_window(result, static_cast<int>(i), extent);
    if (crowded) layers.zoom_marker = *crowded;
    out += "<div class=\"plots\">\n<figure>\n" +
           report::overlay_svg(result, static_cast<int>(i), extent, magnification, layers);
    out += "<figcaption>Photo " + std::to_string(i + 1) + " (" +
           (sized ? std::to_string(photo.image_width_px) + " \u00d7 " +
                        std::to_string(photo.image_height_px) + " px"
                  : std::string("image size unknown: the extent of the traces")) +
           "): <span class=\"key-detected\">\u25cf</span> " +
           std::to_string(photo.detected_px.size()) +
           " detected, <span class=\"key-cad\">\u25cb</span> " +
           std::to_string(photo.predicted_cad_px.size()) +
           " predicted by the CAD stone, <span class=\"key-fitted\">\u00d7</span> " +
           std::to_string(photo.predicted_fitted_px.size()) +
           " predicted by the fitted stone; lines run from each matched detection toward its "
           "fitted prediction, magnified \u00d7" +
           fixed(magnification, 0) + "." +
           (layers.background_uri.empty() ? "" : " Behind them the photo, as a negative.") +
           "</figcaption>\n</figure>\n";
    if (crowded) out += report::zoom_figure_html(result, static_cast<int>(i), *crowded, layers);
    out += "</div>\n";
  }
  return out + "</section>\n";
}

std::string residuals_html(const ReconstructResult& result) {
  const size_t count = finite_residuals(result).size();
  std::string out = "<section id=\"residuals\">\n<h2>Residuals</h2>\n<div class=\"plots\">\n";
  out += "<figure>\n" + report::scatter_svg(result) +
         "<figcaption>Detected minus fitted position of the " + std::to_string(count) +
         " matched traces (colour: photo); dashed circle: RMS " + fixed(result.rms_px, 3) +
         " px.</figcaption>\n</figure>\n";
  out += "<figure>\n" + report::histogram_svg(result) +
         "<figcaption>Residual magnitudes; dashed line: RMS.</figcaption>\n</figure>\n";
  return out + "</div>\n</section>\n";
}

std::string deviation_cell(double deviation, double sigma, int minimum_decimals) {
  const bool flagged = beyond_3_sigma(deviation, sigma);
  return std::string("<td") + (flagged ? " class=\"beyond-3-sigma\"" : "") + ">" +
         with_sigma(deviation, sigma, minimum_decimals, " \u00b1 ") + "</td>";
}

std::string deviations_html(const ReconstructResult& result) {
  std::string out = "<section id=\"deviation-section\">\n<h2>Facet deviations from CAD</h2>\n";
  if (result.deviations.empty()) return out + "<p>No facet deviations.</p>\n</section>\n";
  out +=
      "<p>Cells beyond 3\u03c3 are highlighted. The normal deviation is the angle between the "
      "fitted and the CAD normal. Traces: the matched traces whose path meets the facet; "
      "fewer than " +
      std::to_string(kFewTraces) +
      " (highlighted) cannot show a wrong match, and the facet's \u03c3 then trusts it.</p>\n"
      "<table id=\"deviations\">\n<thead><tr><th>facet</th><th>normal (deg)</th>"
      "<th>distance (mm)</th><th>traces</th></tr></thead>\n<tbody>\n";
  for (const FacetDeviation& d : result.deviations) {
    const bool few = d.matched_traces < kFewTraces;
    out += "<tr><td>" + escaped(d.name) + "</td>" +
           deviation_cell(d.normal_deg, d.normal_sigma_deg, 4) +
           deviation_cell(d.distance_mm, d.distance_sigma_mm, 4) + "<td" +
           (few ? " class=\"few-traces\"" : "") + ">" + std::to_string(d.matched_traces) +
           "</td></tr>\n";
  }
  return out + "</tbody>\n</table>\n</section>\n";
}

std::string parameters_html(const ReconstructResult& result) {
  std::string out = "<section id=\"parameter-section\">\n<h2>Parameters</h2>\n";
  if (result.parameters.empty()) return out + "<p>No parameters.</p>\n</section>\n";
  out +=
      "<table id=\"parameters\">\n<thead><tr><th>parameter</th><th>value \u00b1 \u03c3</th>"
      "<th>prior \u03c3</th><th>\u03c3 / prior</th><th>status</th></tr></thead>\n<tbody>\n";
  for (const FittedParameter& p : result.parameters) {
    const double ratio =
        p.prior_sigma > 0.0 ? p.sigma / p.prior_sigma : std::numeric_limits<double>::quiet_NaN();
    const int prior_decimals = decimals_for_sigma(p.prior_sigma, 6);
    out += std::string("<tr") + (p.determined ? "" : " class=\"held\"") + "><td>" +
           escaped(p.name) + "</td><td>" +
           with_sigma(p.value, p.sigma, decimals_for_sigma(p.prior_sigma, 4), " \u00b1 ") +
           "</td><td>" + fixed(p.prior_sigma, prior_decimals) + "</td><td>" + fixed(ratio, 3) +
           "</td><td>" + (p.determined ? "determined" : "held at prior") + "</td></tr>\n";
  }
  return out + "</tbody>\n</table>\n</section>\n";
}

std::string log_html(const ReconstructResult& result) {
  std::string out = "<section id=\"log-section\">\n<h2>Rounds</h2>\n";
  if (result.log.empty()) return out + "<p>No rounds logged.</p>\n</section>\n";
  out += "<ol id=\"log\">\n";
  for (const std::string& line : result.log) out += "<li>" + escaped(line) + "</li>\n";
  return out + "</ol>\n</section>\n";
}

const char* const kStyle =
    R"(body { font-family: sans-serif; margin: 2em; color: #222; max-width: 70em; }
h1 { font-size: 1.5em; }
h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-variant-numeric: tabular-nums; }
th, td { padding: 0.2em 0.8em; border-bottom: 1px solid #eee; text-align: left; }
td { font-family: monospace; }
.summary th { font-weight: normal; color: #555; }
td.beyond-3-sigma { background: #ffd9d9; font-weight: bold; }
td.few-traces { background: #fff1c2; font-weight: bold; }
tr.held td { color: #888; font-style: italic; }
figure { margin: 1em 0; }
svg.overlay { width: 100%; max-width: 50em; height: auto; border: 1px solid #ccc; }
svg.overlay-zoom { width: 24em; height: auto; border: 2px dashed #e08a00; }
svg.scatter { width: 26em; height: auto; }
svg.histogram { width: 32em; height: auto; }
svg text { font-family: sans-serif; font-size: 12px; fill: #333; }
.plots { display: flex; flex-wrap: wrap; gap: 2em; }
.key-detected { color: #1f5fbf; }
.key-cad { color: #888; }
.key-fitted { color: #d62728; font-weight: bold; }
ol#log { font-family: monospace; }
#status.status-ok h2 { color: #1a7f37; }
#status.status-unreliable { border: 2px solid #c00; padding: 0 1em; color: #c00; }
#status.status-unreliable h2 { color: #c00; border-bottom-color: #c00; }
)";

}  // namespace

double overlay_residual_magnification(double rms_px, double image_size_px) {
  const double minimum = 20.0, maximum = 10000.0;
  if (!(rms_px > 0.0) || !std::isfinite(rms_px) || !(image_size_px > 0.0)) return minimum;
  const double wanted = 0.03 * image_size_px / rms_px;
  if (!std::isfinite(wanted)) return maximum;
  const double power = std::pow(10.0, std::floor(std::log10(wanted) + 1e-9));
  double nice = power;
  for (double multiple : {2.0, 5.0}) {
    if (multiple * power <= wanted * (1.0 + 1e-9)) nice = multiple * power;
  }
  return std::clamp(nice, minimum, maximum);
}

std::string reconstruct_report_html(const ReconstructResult& result, const std::string& title_text,
                                    const std::vector<std::string>& photo_backgrounds) {
  const std::string title = title_text.empty() ? "facetlab reconstruction" : title_text;
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out +=
      "<title>" + escaped(title) + "</title>\n<style>\n" + kStyle + "</style>\n</head>\n<body>\n";
  out += "<h1>" + escaped(title) + "</h1>\n";
  out += status_html(result);
  out += summary_html(result);
  out += photos_html(result, photo_backgrounds);
  out += residuals_html(result);
  out += deviations_html(result);
  out += parameters_html(result);
  out += log_html(result);
  return out + "</body>\n</html>\n";
}

}  // namespace facetlab::inverse
