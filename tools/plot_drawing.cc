#include "tools/plot_drawing.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "util/atomic_file.h"
#include "util/math.h"

namespace facetlab::cli::plot {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// "1e-3" for a power of ten.
std::string decade_label(int exponent) {
  return "1e" + std::to_string(exponent);
}

// Rings every 15 deg from the pole, spokes every 45 deg of azimuth (labelled outside the
// rim), and the disc's caption above it.
void draw_polar_grid(cv::Mat& image, const Eigen::Vector2d& center, double radius_px,
                     const std::string& caption) {
  for (int spoke_deg = 0; spoke_deg < 360; spoke_deg += 45) {
    const double a = spoke_deg * kRadPerDeg;
    const Eigen::Vector2d along(std::cos(a), -std::sin(a));
    cv::line(image, fixed_point(center), fixed_point(center + radius_px * along), kGrid, 1,
             cv::LINE_AA, kShiftBits);
    const Align align = spoke_deg == 90 || spoke_deg == 270   ? Align::kCenter
                        : (spoke_deg < 90 || spoke_deg > 270) ? Align::kLeft
                                                              : Align::kRight;
    put_text(image, std::to_string(spoke_deg), center + (radius_px + 10.0) * along, 0.45, align);
  }
  for (int ring_deg = 15; ring_deg <= 90; ring_deg += 15) {
    stroke_circle(image, center, radius_px * ring_deg / 90.0, ring_deg == 90 ? kRim : kGrid,
                  ring_deg == 90 ? 2 : 1);
  }
  put_text(image, caption, center - Eigen::Vector2d(0.0, radius_px + 36.0), 0.52, Align::kCenter);
}

// Ring labels (deg from the pole) between the 45 and 90 deg spokes, drawn over the beams
// with a white halo so that they stay readable where beams are dense.
void draw_ring_labels(cv::Mat& image, const Eigen::Vector2d& center, double radius_px) {
  const double a = 67.5 * kRadPerDeg;
  for (int ring_deg = 15; ring_deg <= 75; ring_deg += 15) {
    const Eigen::Vector2d at =
        center + (radius_px * ring_deg / 90.0 - 8.0) * Eigen::Vector2d(std::cos(a), -std::sin(a));
    put_text(image, std::to_string(ring_deg), at, 0.38, Align::kCenter, kWhite, 4);
    put_text(image, std::to_string(ring_deg), at, 0.38, Align::kCenter, kRim);
  }
}

}  // namespace

void put_text(cv::Mat& image, const std::string& text, const Eigen::Vector2d& anchor, double scale,
              Align align, const cv::Scalar& color, int thickness) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  double x = anchor.x();
  if (align == Align::kCenter) x -= size.width / 2.0;
  if (align == Align::kRight) x -= size.width;
  // The anchor is the vertical middle of the text.
  const cv::Point origin(static_cast<int>(std::lround(x)),
                         static_cast<int>(std::lround(anchor.y() + size.height / 2.0)));
  cv::putText(image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

cv::Point fixed_point(const Eigen::Vector2d& p) {
  const double scale = 1 << kShiftBits;
  return {static_cast<int>(std::lround(p.x() * scale)),
          static_cast<int>(std::lround(p.y() * scale))};
}

void fill_circle(cv::Mat& image, const Eigen::Vector2d& center, double radius_px,
                 const cv::Scalar& color) {
  cv::circle(image, fixed_point(center),
             static_cast<int>(std::lround(radius_px * (1 << kShiftBits))), color, cv::FILLED,
             cv::LINE_AA, kShiftBits);
}

void stroke_circle(cv::Mat& image, const Eigen::Vector2d& center, double radius_px,
                   const cv::Scalar& color, int thickness) {
  cv::circle(image, fixed_point(center),
             static_cast<int>(std::lround(radius_px * (1 << kShiftBits))), color, thickness,
             cv::LINE_AA, kShiftBits);
}

std::string printf_string(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

LogShade::LogShade(double largest_value) : top_log10_(std::log10(largest_value)) {}

double LogShade::darkness(double value) const {
  const double t = (std::log10(value) - (top_log10_ - kDecades)) / kDecades;
  return std::clamp(t, 0.0, 1.0);
}

cv::Scalar LogShade::color(double value) const {
  const double grey = 225.0 * (1.0 - darkness(value));
  return cv::Scalar(grey, grey, grey);
}

cv::Scalar LogShade::outline(double value) const {
  const double grey = 0.7 * 225.0 * (1.0 - darkness(value));
  return cv::Scalar(grey, grey, grey);
}

int LogShade::top_decade() const {
  return static_cast<int>(std::floor(top_log10_ + 1e-9));
}

void draw_decade_legend(cv::Mat& image, const LogShade& shade, const Eigen::Vector2d& top_left,
                        const std::string& heading, const std::string& unit) {
  put_text(image, heading, top_left, 0.5);
  put_text(image, unit, top_left + Eigen::Vector2d(0.0, 18.0), 0.45);
  for (int k = 0; k <= static_cast<int>(kDecades); ++k) {
    const int exponent = shade.top_decade() - k;
    const double value = std::pow(10.0, exponent);
    const Eigen::Vector2d swatch = top_left + Eigen::Vector2d(10.0, 46.0 + 26.0 * k);
    fill_circle(image, swatch, 8.0, shade.color(value));
    stroke_circle(image, swatch, 8.0, shade.outline(value));
    put_text(image, decade_label(exponent), swatch + Eigen::Vector2d(16.0, 0.0), 0.45);
  }
}

std::string energy_line(const forward::TraceResult& result) {
  const auto& e = result.energy;
  auto percent = [&](double w) {
    return printf_string("%.2f%%", e.input_w > 0 ? 100.0 * w / e.input_w : 0.0);
  };
  return "input " + printf_string("%.3e W", e.input_w) + ": exited " + percent(e.exited_w) +
         ", absorbed " + percent(e.absorbed_w) + ", untraced " + percent(e.untraced_w) +
         ", missed " + percent(e.missed_w) + ", balance error " +
         printf_string("%.1e", e.relative_error()) +
         (result.stopped_by_beam_limit ? " (stopped by the beam limit)" : "");
}

cv::Mat blank_image(const PolarPlotLayout& layout) {
  return cv::Mat(layout.height_px, layout.width_px, CV_8UC3, kWhite);
}

void write_png(const cv::Mat& image, const std::string& path) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw std::runtime_error("cannot encode PNG for " + path);
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

Eigen::Vector2d project(const PolarPlotLayout& layout, const Eigen::Vector3d& direction,
                        bool upper_hemisphere) {
  const Eigen::Vector3d d = direction.normalized();
  const double from_pole_rad = std::acos(std::clamp(upper_hemisphere ? d.z() : -d.z(), -1.0, 1.0));
  const double azimuth_rad = std::atan2(d.y(), d.x());
  const double r = layout.disc_radius_px * from_pole_rad / (kPi / 2.0);
  const Eigen::Vector2d& center =
      upper_hemisphere ? layout.upper_center_px : layout.lower_center_px;
  return center + r * Eigen::Vector2d(std::cos(azimuth_rad), -std::sin(azimuth_rad));
}

void draw_hemisphere_grids(cv::Mat& image, const PolarPlotLayout& layout) {
  draw_polar_grid(image, layout.upper_center_px, layout.disc_radius_px,
                  "upper hemisphere z > 0 (toward the laser)");
  draw_polar_grid(image, layout.lower_center_px, layout.disc_radius_px, "lower hemisphere z < 0");
}

void draw_hemisphere_ring_labels(cv::Mat& image, const PolarPlotLayout& layout) {
  draw_ring_labels(image, layout.upper_center_px, layout.disc_radius_px);
  draw_ring_labels(image, layout.lower_center_px, layout.disc_radius_px);
}

}  // namespace facetlab::cli::plot
