#include "tools/report_plots.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "tools/report_format.h"
#include "tools/report_html.h"

namespace facetlab::inverse::report {
namespace {

// A coordinate inside an SVG: 1/100 of its unit is far below what a screen shows.
std::string coordinate(double value) {
  return fixed(value, 2);
}

bool finite(const Eigen::Vector2d& point) {
  return point.allFinite();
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

// The photo under the traces, stretched over the image's pixels ([-0.5, w - 0.5) etc.), at
// half opacity so that the markers stand out on its traces.
std::string photo_image_svg(const OverlayLayers& layers, const PhotoTraces& photo) {
  if (layers.background_by_reference) {
    return "<use class=\"photo\" href=\"#" + escaped(layers.background_id) + "\"/>\n";
  }
  const std::string id =
      layers.background_id.empty() ? "" : " id=\"" + escaped(layers.background_id) + "\"";
  const std::string& uri = layers.background_uri;
  return "<image class=\"photo\"" + id + " x=\"-0.5\" y=\"-0.5\" width=\"" +
         coordinate(photo.image_width_px) + "\" height=\"" + coordinate(photo.image_height_px) +
         "\" preserveAspectRatio=\"none\" opacity=\"0.5\" href=\"" + escaped(uri) + "\"/>\n";
}

// Pixel coordinates along the top (u) and left (v) edges, drawn inside the image so that the
// viewBox stays the image itself; labels on a white halo to stay readable over the photo.
std::string image_axes_svg(const Extent& extent, double unit) {
  const double font = 3.2 * unit;
  // An inline style, so that the page's text size for plots does not shrink it.
  const std::string text_style = " style=\"font-size:" + coordinate(font) +
                                 "px\" stroke=\"#fff\" stroke-width=\"" + coordinate(0.5 * unit) +
                                 "\" paint-order=\"stroke\"";
  const std::string tick_style = "stroke=\"#444\" stroke-width=\"" + coordinate(0.3 * unit) + "\"";
  std::string out = "<g class=\"axes\">\n";
  const Ticks u = nice_ticks(extent.left, extent.left + extent.width, 8, 1e-9);
  for (double at : u.positions) {
    out += svg_line(at, extent.top, at, extent.top + 2.0 * unit, tick_style);
    if (at - extent.left > 8.0 * unit) {
      out +=
          svg_text(at, extent.top + 2.5 * unit + font, "middle", fixed(at, u.decimals), text_style);
    }
  }
  const Ticks v = nice_ticks(extent.top, extent.top + extent.height, 8, 1e-9);
  for (double at : v.positions) {
    out += svg_line(extent.left, at, extent.left + 2.0 * unit, at, tick_style);
    if (at - extent.top > 8.0 * unit) {
      out += svg_text(extent.left + 2.5 * unit, at + 0.35 * font, "start", fixed(at, v.decimals),
                      text_style);
    }
  }
  out += svg_text(extent.left + 2.5 * unit, extent.top + 2.5 * unit + font, "start", "u, v (px)",
                  text_style + " font-weight=\"bold\"");
  return out + "</g>\n";
}

std::string zoom_marker_svg(const Extent& zoom, double unit) {
  return "<rect class=\"zoom-marker\" x=\"" + coordinate(zoom.left) + "\" y=\"" +
         coordinate(zoom.top) + "\" width=\"" + coordinate(zoom.width) + "\" height=\"" +
         coordinate(zoom.height) + "\" fill=\"none\" stroke=\"#e08a00\" stroke-width=\"" +
         coordinate(0.5 * unit) + "\" stroke-dasharray=\"" + coordinate(2.0 * unit) + "\"/>\n";
}

}  // namespace

std::vector<const TraceResidual*> finite_residuals(const ReconstructResult& result) {
  std::vector<const TraceResidual*> out;
  for (const TraceResidual& residual : result.residuals) {
    if (finite(residual.detected_px) && finite(residual.predicted_px)) out.push_back(&residual);
  }
  return out;
}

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

double residual_rms_px(const ReconstructResult& result) {
  const std::vector<const TraceResidual*> residuals = finite_residuals(result);
  double sum_px2 = 0.0;
  for (const TraceResidual* residual : residuals) sum_px2 += residual_px(*residual).squaredNorm();
  return residuals.empty() ? 0.0 : std::sqrt(sum_px2 / residuals.size());
}

std::string overlay_svg(const ReconstructResult& result, int photo_index, const Extent& extent,
                        double magnification, const OverlayLayers& layers) {
  const PhotoTraces& photo = result.photos[photo_index];
  // Marker sizes follow the image, so a 500-pixel and a 4000-pixel photo look alike.
  const double unit = layers.marker_unit_px > 0.0 ? layers.marker_unit_px
                                                  : std::max(extent.width, extent.height) / 200.0;
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"" +
                    escaped(layers.css_class) + "\" viewBox=\"" + coordinate(extent.left) + " " +
                    coordinate(extent.top) + " " + coordinate(extent.width) + " " +
                    coordinate(extent.height) + "\" role=\"img\">\n";
  out += "<rect x=\"" + coordinate(extent.left) + "\" y=\"" + coordinate(extent.top) +
         "\" width=\"" + coordinate(extent.width) + "\" height=\"" + coordinate(extent.height) +
         "\" fill=\"#f6f6f6\" stroke=\"#999\" stroke-width=\"" + coordinate(unit * 0.3) + "\"/>\n";
  if (!layers.background_uri.empty() && photo.image_width_px > 0 && photo.image_height_px > 0) {
    out += photo_image_svg(layers, photo);
  }
  if (layers.axes) out += image_axes_svg(extent, unit);
  if (layers.zoom_marker.width > 0.0) out += zoom_marker_svg(layers.zoom_marker, unit);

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

std::optional<Extent> crowded_window(const ReconstructResult& result, int photo_index,
                                     const Extent& extent) {
  const PhotoTraces& photo = result.photos[photo_index];
  std::vector<Eigen::Vector2d> points;  // every marker the overlay draws
  for (const auto* list :
       {&photo.detected_px, &photo.predicted_cad_px, &photo.predicted_fitted_px}) {
    for (const Eigen::Vector2d& p : *list) {
      if (finite(p)) points.push_back(p);
    }
  }
  const double side = std::max(extent.width, extent.height) / 5.0;
  const double expected =
      static_cast<double>(points.size()) * side * side / (extent.width * extent.height);
  // Windows centred on each trace: the densest of them is close to the densest overall.
  int best = 0;
  Eigen::Vector2d best_centre = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& centre : points) {
    int inside = 0;
    for (const Eigen::Vector2d& p : points) {
      inside += (p - centre).cwiseAbs().maxCoeff() <= 0.5 * side;
    }
    if (inside > best) {
      best = inside;
      best_centre = centre;
    }
  }
  if (best < 6 || best < 3.0 * expected) return std::nullopt;
  Extent window;
  window.width = window.height = side;
  // Kept inside the extent, so the inset shows no empty margin beyond the image.
  window.left = std::clamp(best_centre.x() - 0.5 * side, extent.left,
                           extent.left + std::max(0.0, extent.width - side));
  window.top = std::clamp(best_centre.y() - 0.5 * side, extent.top,
                          extent.top + std::max(0.0, extent.height - side));
  return window;
}

std::string zoom_figure_html(const ReconstructResult& result, int photo_index, const Extent& window,
                             const OverlayLayers& layers) {
  OverlayLayers zoomed = layers;
  zoomed.zoom_marker = Extent{0.0, 0.0, 0.0, 0.0};
  zoomed.css_class = "overlay-zoom";
  zoomed.background_by_reference = !layers.background_id.empty();
  // Markers half the overview's size in image pixels, so the crowded ones come apart.
  const Extent whole_extent = overlay_extent(result, photo_index);
  zoomed.marker_unit_px = 0.5 * std::max(whole_extent.width, whole_extent.height) / 200.0;
  const double magnification = overlay_residual_magnification(
      residual_rms_px(result), std::max(window.width, window.height));
  const Extent whole = overlay_extent(result, photo_index);
  const double zoom = std::max(whole.width, whole.height) / std::max(window.width, window.height);
  return "<figure>\n" + overlay_svg(result, photo_index, window, magnification, zoomed) +
         "<figcaption>The most crowded part, zoomed \u00d7" + fixed(zoom, 0) + ": u " +
         fixed(window.left, 0) + "\u2013" + fixed(window.left + window.width, 0) + ", v " +
         fixed(window.top, 0) + "\u2013" + fixed(window.top + window.height, 0) +
         " px (dashed orange frame in the photo); residual lines magnified \u00d7" +
         fixed(magnification, 0) + ".</figcaption>\n</figure>\n";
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

}  // namespace facetlab::inverse::report
