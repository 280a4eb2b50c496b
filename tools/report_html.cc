#include "tools/report_html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "util/markup_text.h"

namespace facetlab::inverse {
namespace {

// ---------------------------------------------------------------------------------------
// Text for element content or a double-quoted attribute (util/markup_text.h).
std::string escaped(const std::string& text) {
  return markup_escaped(text, Markup::kHtml);
}

// For stdout: printable ASCII stays, everything else (a newline in a facet name would break
// the line structure) becomes '?'.
std::string plain(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    const unsigned char byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte > 0x7E) c = '?';
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Numbers

const char* const kNoNumber = "\u2013";  // en dash, for values that are not finite

std::string fixed(double value, int decimals) {
  if (!std::isfinite(value)) return kNoNumber;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string text = buffer;
  // "-0.000" says nothing "0.000" does not.
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

// Decimals that show a standard deviation with two significant digits (0.0123 -> 0.012),
// and so the value it belongs to to the same place; `fallback` when sigma gives no scale.
int decimals_for_sigma(double sigma, int fallback) {
  if (!std::isfinite(sigma) || sigma <= 0.0) return fallback;
  // The 1e-9 keeps exact powers of ten (0.001) from landing a digit lower through rounding.
  return std::clamp(1 - static_cast<int>(std::floor(std::log10(sigma) + 1e-9)), 0, 10);
}

std::string with_sigma(double value, double sigma, int minimum_decimals, const char* separator) {
  const int decimals = std::max(minimum_decimals, decimals_for_sigma(sigma, minimum_decimals));
  return fixed(value, decimals) + separator + fixed(sigma, decimals);
}

// A coordinate inside an SVG: 1/100 of its unit is far below what a screen shows.
std::string coordinate(double value) {
  return fixed(value, 2);
}

bool finite(const Eigen::Vector2d& point) {
  return point.allFinite();
}

// A deviation is significant when it exceeds 3 sigma; with no usable sigma it cannot be.
bool beyond_3_sigma(double deviation, double sigma) {
  return std::isfinite(deviation) && std::isfinite(sigma) && sigma > 0.0 &&
         std::abs(deviation) > 3.0 * sigma;
}

// ---------------------------------------------------------------------------------------
// Plot frames

// Round tick positions covering [low, high]: steps of 1, 2 or 5 times a power of ten, about
// `target` of them.
struct Ticks {
  std::vector<double> positions;
  int decimals = 0;
};

Ticks nice_ticks(double low, double high, int target, double minimum_step) {
  Ticks ticks;
  const double span = high - low;
  if (!(span > 0.0) || !std::isfinite(span)) return ticks;
  const double rough = std::max(span / target, minimum_step);
  const double power = std::pow(10.0, std::floor(std::log10(rough)));
  double step = 10.0 * power;
  for (double multiple : {1.0, 2.0, 5.0}) {
    if (multiple * power >= rough) {
      step = multiple * power;
      break;
    }
  }
  ticks.decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  // Multiples of the step (not repeated sums) so that labels land on round values.
  const double first = std::ceil(low / step - 1e-9);
  for (int k = 0; k <= 4 * target && (first + k) * step <= high + 1e-9 * step; ++k) {
    const double at = (first + k) * step;
    ticks.positions.push_back(std::abs(at) < 1e-12 * step ? 0.0 : at);
  }
  return ticks;
}

// Maps data (x right, y up unless y_down) into a plot area of an SVG drawing.
struct PlotFrame {
  double x_low, x_high, y_low, y_high;  // data range
  double left, top, width, height;      // plot area in SVG units
  bool y_down = false;

  double x(double value) const { return left + (value - x_low) / (x_high - x_low) * width; }
  double y(double value) const {
    const double fraction = (value - y_low) / (y_high - y_low);
    return y_down ? top + fraction * height : top + (1.0 - fraction) * height;
  }
};

std::string svg_text(double x, double y, const std::string& anchor, const std::string& text,
                     const std::string& extra = "") {
  return "<text x=\"" + coordinate(x) + "\" y=\"" + coordinate(y) + "\" text-anchor=\"" + anchor +
         "\"" + extra + ">" + escaped(text) + "</text>\n";
}

std::string svg_line(double x0, double y0, double x1, double y1, const std::string& style) {
  return "<line x1=\"" + coordinate(x0) + "\" y1=\"" + coordinate(y0) + "\" x2=\"" +
         coordinate(x1) + "\" y2=\"" + coordinate(y1) + "\" " + style + "/>\n";
}

// Frame, ticks with labels and axis titles around a plot area.
std::string axes_svg(const PlotFrame& frame, const Ticks& x_ticks, const Ticks& y_ticks,
                     const std::string& x_title, const std::string& y_title) {
  std::string out = "<g class=\"axes\">\n";
  out += "<rect x=\"" + coordinate(frame.left) + "\" y=\"" + coordinate(frame.top) + "\" width=\"" +
         coordinate(frame.width) + "\" height=\"" + coordinate(frame.height) +
         "\" fill=\"none\" stroke=\"#444\"/>\n";
  const double bottom = frame.top + frame.height;
  for (double at : x_ticks.positions) {
    const double x = frame.x(at);
    out += svg_line(x, bottom, x, bottom + 5, "stroke=\"#444\"");
    out += svg_text(x, bottom + 18, "middle", fixed(at, x_ticks.decimals));
  }
  for (double at : y_ticks.positions) {
    const double y = frame.y(at);
    out += svg_line(frame.left - 5, y, frame.left, y, "stroke=\"#444\"");
    out += svg_text(frame.left - 8, y + 4, "end", fixed(at, y_ticks.decimals));
  }
  out += svg_text(frame.left + frame.width / 2, bottom + 38, "middle", x_title);
  const double y_middle = frame.top + frame.height / 2;
  out += svg_text(14, y_middle, "middle", y_title,
                  " transform=\"rotate(-90 14 " + coordinate(y_middle) + ")\"");
  return out + "</g>\n";
}

std::string svg_open(const std::string& css_class, double width, double height) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"" + css_class + "\" viewBox=\"0 0 " +
         coordinate(width) + " " + coordinate(height) + "\" role=\"img\">\n";
}

// Colours for several photos in the residual plots.
const char* photo_colour(int photo) {
  static const char* const palette[] = {"#1f5fbf", "#d9730d", "#2b9a3e",
                                        "#8e44ad", "#b8860b", "#17a2b8"};
  const int count = static_cast<int>(std::size(palette));
  return palette[((photo % count) + count) % count];
}

Eigen::Vector2d residual_px(const TraceResidual& residual) {
  return residual.detected_px - residual.predicted_px;
}

std::vector<const TraceResidual*> finite_residuals(const ReconstructResult& result) {
  std::vector<const TraceResidual*> out;
  for (const TraceResidual& residual : result.residuals) {
    if (finite(residual.detected_px) && finite(residual.predicted_px)) out.push_back(&residual);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Sections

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
  out += summary_row("RMS residual", fixed(result.rms_cad_px, 3) + " px (CAD) \u2192 " +
                                         fixed(result.rms_px, 3) + " px (fitted)");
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
  out += summary_row("facets beyond 3\u03c3", std::to_string(significant) + " of " +
                                                  std::to_string(result.deviations.size()));
  return out + "</table>\n</section>\n";
}

// The extent an overlay shows: the image, or, when its size is not known, the traces.
struct Extent {
  double left = -0.5, top = -0.5, width = 100.0, height = 100.0;
};

Extent overlay_extent(const ReconstructResult& result, int photo_index) {
  const PhotoTraces& photo = result.photos[photo_index];
  Extent extent;
  if (photo.image_width_px > 0 && photo.image_height_px > 0) {
    // OpenCV pixels: the image spans [-0.5, w - 0.5) x [-0.5, h - 0.5).
    extent.width = photo.image_width_px;
    extent.height = photo.image_height_px;
    return extent;
  }
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d high = -low;
  for (const auto* list :
       {&photo.detected_px, &photo.predicted_cad_px, &photo.predicted_fitted_px}) {
    for (const Eigen::Vector2d& point : *list) {
      if (!finite(point)) continue;
      low = low.cwiseMin(point);
      high = high.cwiseMax(point);
    }
  }
  if (!(high.x() >= low.x())) return extent;  // nothing to show: a 100 x 100 empty frame
  const double margin = std::max(10.0, 0.05 * (high - low).maxCoeff());
  extent.left = low.x() - margin;
  extent.top = low.y() - margin;
  extent.width = high.x() - low.x() + 2 * margin;
  extent.height = high.y() - low.y() + 2 * margin;
  return extent;
}

// Root mean square of |detected - predicted| over the drawable residuals; 0 when there are none.
double residual_rms_px(const ReconstructResult& result) {
  const std::vector<const TraceResidual*> residuals = finite_residuals(result);
  double sum_px2 = 0.0;
  for (const TraceResidual* residual : residuals) sum_px2 += residual_px(*residual).squaredNorm();
  return residuals.empty() ? 0.0 : std::sqrt(sum_px2 / residuals.size());
}

std::string overlay_svg(const ReconstructResult& result, int photo_index, const Extent& extent,
                        double magnification) {
  const PhotoTraces& photo = result.photos[photo_index];
  // Marker sizes follow the image, so a 500-pixel and a 4000-pixel photo look alike.
  const double unit = std::max(extent.width, extent.height) / 200.0;
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"overlay\" viewBox=\"" +
                    coordinate(extent.left) + " " + coordinate(extent.top) + " " +
                    coordinate(extent.width) + " " + coordinate(extent.height) +
                    "\" role=\"img\">\n";
  out += "<rect x=\"" + coordinate(extent.left) + "\" y=\"" + coordinate(extent.top) +
         "\" width=\"" + coordinate(extent.width) + "\" height=\"" + coordinate(extent.height) +
         "\" fill=\"#f6f6f6\" stroke=\"#999\" stroke-width=\"" + coordinate(unit * 0.3) + "\"/>\n";

  out += "<g class=\"detected\" fill=\"#1f5fbf\">\n";
  for (const Eigen::Vector2d& p : photo.detected_px) {
    if (!finite(p)) continue;
    out += "<circle cx=\"" + coordinate(p.x()) + "\" cy=\"" + coordinate(p.y()) + "\" r=\"" +
           coordinate(unit * 0.7) + "\"/>\n";
  }
  out += "</g>\n<g class=\"cad\" fill=\"none\" stroke=\"#888\" stroke-width=\"" +
         coordinate(unit * 0.3) + "\">\n";
  for (const Eigen::Vector2d& p : photo.predicted_cad_px) {
    if (!finite(p)) continue;
    out += "<circle cx=\"" + coordinate(p.x()) + "\" cy=\"" + coordinate(p.y()) + "\" r=\"" +
           coordinate(unit * 1.8) + "\"/>\n";
  }
  out += "</g>\n";

  // All crosses in one path, and all residual lines in another: a photo may hold hundreds.
  std::string crosses;
  const double arm = unit * 1.2;
  for (const Eigen::Vector2d& p : photo.predicted_fitted_px) {
    if (!finite(p)) continue;
    crosses += "M" + coordinate(p.x() - arm) + " " + coordinate(p.y() - arm) + "L" +
               coordinate(p.x() + arm) + " " + coordinate(p.y() + arm) + "M" +
               coordinate(p.x() - arm) + " " + coordinate(p.y() + arm) + "L" +
               coordinate(p.x() + arm) + " " + coordinate(p.y() - arm);
  }
  if (!crosses.empty()) {
    out += "<path class=\"fitted\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"" +
           coordinate(unit * 0.25) + "\" d=\"" + crosses + "\"/>\n";
  }
  std::string lines;
  for (const TraceResidual* residual : finite_residuals(result)) {
    if (residual->photo != photo_index) continue;
    const Eigen::Vector2d from = residual->detected_px;
    const Eigen::Vector2d to =
        from + magnification * (residual->predicted_px - residual->detected_px);
    lines += "M" + coordinate(from.x()) + " " + coordinate(from.y()) + "L" + coordinate(to.x()) +
             " " + coordinate(to.y());
  }
  if (!lines.empty()) {
    out += "<path class=\"residual\" fill=\"none\" stroke=\"#111\" stroke-width=\"" +
           coordinate(unit * 0.25) + "\" d=\"" + lines + "\"/>\n";
  }
  return out + "</svg>\n";
}

std::string photos_html(const ReconstructResult& result) {
  std::string out = "<section id=\"photos\">\n<h2>Traces in the photos</h2>\n";
  if (result.photos.empty()) return out + "<p>No photos.</p>\n</section>\n";
  const double rms_px = residual_rms_px(result);
  for (size_t i = 0; i < result.photos.size(); ++i) {
    const PhotoTraces& photo = result.photos[i];
    const bool sized = photo.image_width_px > 0 && photo.image_height_px > 0;
    const Extent extent = overlay_extent(result, static_cast<int>(i));
    const double magnification =
        overlay_residual_magnification(rms_px, std::max(extent.width, extent.height));
    out += "<figure>\n" + overlay_svg(result, static_cast<int>(i), extent, magnification);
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
           fixed(magnification, 0) + ".</figcaption>\n</figure>\n";
  }
  return out + "</section>\n";
}

std::string scatter_svg(const ReconstructResult& result) {
  const std::vector<const TraceResidual*> residuals = finite_residuals(result);
  double range_px = std::isfinite(result.rms_px) ? std::abs(result.rms_px) : 0.0;
  for (const TraceResidual* residual : residuals) {
    range_px = std::max(range_px, residual_px(*residual).cwiseAbs().maxCoeff());
  }
  range_px = range_px > 0.0 ? 1.15 * range_px : 1.0;
  const double size = 420;
  const PlotFrame frame{-range_px, range_px,  -range_px, range_px, 70,
                        20,        size - 90, size - 90, true};
  std::string out = svg_open("scatter", size, size);
  const Ticks ticks = nice_ticks(-range_px, range_px, 6, 0.0);
  out += svg_line(frame.x(0), frame.top, frame.x(0), frame.top + frame.height, "stroke=\"#ccc\"");
  out += svg_line(frame.left, frame.y(0), frame.left + frame.width, frame.y(0), "stroke=\"#ccc\"");
  out += axes_svg(frame, ticks, ticks, "du (px)", "dv (px, down as in the image)");
  if (std::isfinite(result.rms_px) && result.rms_px > 0.0) {
    out += "<circle class=\"rms\" cx=\"" + coordinate(frame.x(0)) + "\" cy=\"" +
           coordinate(frame.y(0)) + "\" r=\"" +
           coordinate(result.rms_px / (2 * range_px) * frame.width) +
           "\" fill=\"none\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>\n";
  }
  out += "<g class=\"points\">\n";
  for (const TraceResidual* residual : residuals) {
    const Eigen::Vector2d d = residual_px(*residual);
    out += "<circle cx=\"" + coordinate(frame.x(d.x())) + "\" cy=\"" + coordinate(frame.y(d.y())) +
           "\" r=\"2.5\" fill=\"" + photo_colour(residual->photo) + "\"/>\n";
  }
  out += "</g>\n";
  if (residuals.empty()) {
    out += svg_text(frame.x(0), frame.y(0) - 8, "middle", "no matched traces");
  }
  return out + "</svg>\n";
}

std::string histogram_svg(const ReconstructResult& result) {
  std::vector<double> magnitudes_px;
  for (const TraceResidual* residual : finite_residuals(result)) {
    magnitudes_px.push_back(residual_px(*residual).norm());
  }
  const double largest_px =
      magnitudes_px.empty() ? 0.0 : *std::max_element(magnitudes_px.begin(), magnitudes_px.end());
  const double range_px = largest_px > 0.0 ? largest_px : 1.0;
  // About sqrt(N) bins (a common rule for a first look), within 5..30.
  const int bins = std::clamp(
      static_cast<int>(std::ceil(std::sqrt(static_cast<double>(magnitudes_px.size())))), 5, 30);
  std::vector<int> counts(bins, 0);
  for (double m : magnitudes_px) {
    counts[std::min(bins - 1, static_cast<int>(m / range_px * bins))] += 1;
  }
  const int highest = std::max(1, *std::max_element(counts.begin(), counts.end()));
  const double width = 520, height = 300;
  const PlotFrame frame{0.0,        range_px,    0.0,  static_cast<double>(highest), 70, 20,
                        width - 90, height - 80, false};
  std::string out = svg_open("histogram", width, height);
  out += "<g class=\"bars\" fill=\"#1f5fbf\">\n";
  for (int b = 0; b < bins; ++b) {
    if (counts[b] == 0) continue;
    const double x0 = frame.x(range_px * b / bins), x1 = frame.x(range_px * (b + 1) / bins);
    const double y_top = frame.y(counts[b]);
    out += "<rect x=\"" + coordinate(x0) + "\" y=\"" + coordinate(y_top) + "\" width=\"" +
           coordinate(std::max(0.0, x1 - x0 - 1.0)) + "\" height=\"" +
           coordinate(frame.y(0) - y_top) + "\"/>\n";
  }
  out += "</g>\n";
  out += axes_svg(frame, nice_ticks(0.0, range_px, 6, 0.0), nice_ticks(0.0, highest, 5, 1.0),
                  "|residual| (px)", "traces");
  if (std::isfinite(result.rms_px) && result.rms_px > 0.0 && result.rms_px <= range_px) {
    const double x = frame.x(result.rms_px);
    out += svg_line(x, frame.top, x, frame.top + frame.height,
                    "class=\"rms\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"");
  }
  if (magnitudes_px.empty()) {
    out += svg_text(frame.left + frame.width / 2, frame.top + frame.height / 2, "middle",
                    "no matched traces");
  }
  return out + "</svg>\n";
}

std::string residuals_html(const ReconstructResult& result) {
  const size_t count = finite_residuals(result).size();
  std::string out = "<section id=\"residuals\">\n<h2>Residuals</h2>\n<div class=\"plots\">\n";
  out += "<figure>\n" + scatter_svg(result) + "<figcaption>Detected minus fitted position of the " +
         std::to_string(count) + " matched traces (colour: photo); dashed circle: RMS " +
         fixed(result.rms_px, 3) + " px.</figcaption>\n</figure>\n";
  out += "<figure>\n" + histogram_svg(result) +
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
svg.scatter { width: 26em; height: auto; }
svg.histogram { width: 32em; height: auto; }
svg text { font-family: sans-serif; font-size: 12px; fill: #333; }
.plots { display: flex; flex-wrap: wrap; gap: 2em; }
.key-detected { color: #1f5fbf; }
.key-cad { color: #888; }
.key-fitted { color: #d62728; font-weight: bold; }
ol#log { font-family: monospace; }
)";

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

std::string reconstruct_report_html(const ReconstructResult& result,
                                    const std::string& title_text) {
  const std::string title = title_text.empty() ? "facetlab reconstruction" : title_text;
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out +=
      "<title>" + escaped(title) + "</title>\n<style>\n" + kStyle + "</style>\n</head>\n<body>\n";
  out += "<h1>" + escaped(title) + "</h1>\n";
  out += summary_html(result);
  out += photos_html(result);
  out += residuals_html(result);
  out += deviations_html(result);
  out += parameters_html(result);
  out += log_html(result);
  return out + "</body>\n</html>\n";
}

namespace {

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

}  // namespace

std::string format_fit_summary(const ReconstructResult& result) {
  int determined = 0;
  for (const FittedParameter& parameter : result.parameters) determined += parameter.determined;
  std::string out = "rms " + fixed(result.rms_cad_px, 3) + " px (CAD) -> " +
                    fixed(result.rms_px, 3) + " px (fitted), " + std::to_string(result.matched) +
                    " traces matched, unmatched " + std::to_string(result.unmatched_predicted) +
                    " predicted and " + std::to_string(result.unmatched_detected) + " detected\n";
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
