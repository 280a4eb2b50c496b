#pragma once

// Drawing shared by the polar plot and the screen plot (tools/polar_plot.h): text, circles
// and polygons at sub-pixel positions, the log-scale grey shades and their legend, the
// discs of the polar projection, and PNG output.

#include <Eigen/Core>
#include <algorithm>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "forward/trace_result.h"
#include "tools/polar_plot.h"

namespace facetlab::cli::plot {

// Darkness spans this many decades below the brightest beam; fainter ones get the faintest
// shade (they are still drawn, so that no exit beam is hidden).
constexpr double kDecades = 6.0;
constexpr int kShiftBits = 4;  // sub-pixel precision of the drawing calls (1/16 px)
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kGrid(210, 210, 210);
const cv::Scalar kRim(110, 110, 110);
const cv::Scalar kHole(60, 60, 220);  // red (BGR): the laser hole is not a trace
const cv::Scalar kWhite(255, 255, 255);

inline constexpr const char* kProjectionNote =
    "equidistant polar projection: radius = angle from the pole (deg), angle = azimuth (deg "
    "from +x toward +y); both discs seen from +z: +x right, +y up";

enum class Align { kLeft, kCenter, kRight };

// Text whose anchor is its vertical middle and, as `align` says, its left end, centre or
// right end.
void put_text(cv::Mat& image, const std::string& text, const Eigen::Vector2d& anchor, double scale,
              Align align = Align::kLeft, const cv::Scalar& color = kInk, int thickness = 1);

// A pixel position in the fixed-point units of the drawing calls (kShiftBits).
cv::Point fixed_point(const Eigen::Vector2d& p);

void fill_circle(cv::Mat& image, const Eigen::Vector2d& center, double radius_px,
                 const cv::Scalar& color);

void stroke_circle(cv::Mat& image, const Eigen::Vector2d& center, double radius_px,
                   const cv::Scalar& color, int thickness = 1);

// One number through a printf format ("%.3g").
std::string printf_string(const char* format, double value);

// Maps positive values to grey levels on a log scale: the largest value black, values
// kDecades below it (or fainter) light grey.
class LogShade {
 public:
  explicit LogShade(double largest_value);
  double darkness(double value) const;
  cv::Scalar color(double value) const;
  // A darker rim so that the faintest spots still stand out from the white paper.
  cv::Scalar outline(double value) const;
  int top_decade() const;

 private:
  double top_log10_;
};

// The legend: one swatch per decade from the largest value's decade down kDecades.
void draw_decade_legend(cv::Mat& image, const LogShade& shade, const Eigen::Vector2d& top_left,
                        const std::string& heading, const std::string& unit);

// The energy balance of a trace on one line: input, exited, absorbed, untraced, missed.
std::string energy_line(const forward::TraceResult& result);

cv::Mat blank_image(const PolarPlotLayout& layout);

// Written atomically; throws when OpenCV cannot encode the image.
void write_png(const cv::Mat& image, const std::string& path);

// Largest positive value of `value(beam)` over the beams, or 0.
template <typename Value>
double largest(const std::vector<const forward::ExitBeam*>& beams, Value value) {
  double out = 0.0;
  for (const forward::ExitBeam* b : beams) out = std::max(out, value(*b));
  return out;
}

// Equidistant azimuthal projection about the pole of the hemisphere chosen by
// `upper_hemisphere`; continues past 90 deg so that a polygon straddling the equator
// stays in one piece.
Eigen::Vector2d project(const PolarPlotLayout& layout, const Eigen::Vector3d& direction,
                        bool upper_hemisphere);

// Both discs' grids (rings every 15 deg, spokes every 45 deg) with their captions.
void draw_hemisphere_grids(cv::Mat& image, const PolarPlotLayout& layout);

// Both discs' ring labels, drawn last so that they stay readable over the beams.
void draw_hemisphere_ring_labels(cv::Mat& image, const PolarPlotLayout& layout);

}  // namespace facetlab::cli::plot
