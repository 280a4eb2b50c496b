#include "tools/polar_plot.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <vector>

#include "util/atomic_file.h"

namespace facetlab::cli {
namespace {

using forward::ExitBeam;
using forward::Screen;
using forward::TraceResult;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;
// Darkness spans this many decades below the brightest beam; fainter ones get the faintest
// shade (they are still drawn, so that no exit beam is hidden).
constexpr double kDecades = 6.0;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kShiftBits = 4;  // sub-pixel precision of the drawing calls (1/16 px)
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kGrid(210, 210, 210);
const cv::Scalar kRim(110, 110, 110);
const cv::Scalar kHole(60, 60, 220);  // red (BGR): the laser hole is not a trace
const cv::Scalar kWhite(255, 255, 255);

enum class Align { kLeft, kCenter, kRight };

void put_text(cv::Mat& image, const std::string& text, const Eigen::Vector2d& anchor, double scale,
              Align align = Align::kLeft, const cv::Scalar& color = kInk, int thickness = 1) {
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
                   const cv::Scalar& color, int thickness = 1) {
  cv::circle(image, fixed_point(center),
             static_cast<int>(std::lround(radius_px * (1 << kShiftBits))), color, thickness,
             cv::LINE_AA, kShiftBits);
}

std::string printf_string(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// "1e-3" for a power of ten.
std::string decade_label(int exponent) {
  return "1e" + std::to_string(exponent);
}

// Maps positive values to grey levels on a log scale: the largest value black, values
// kDecades below it (or fainter) light grey.
class LogShade {
 public:
  explicit LogShade(double largest_value) : top_log10_(std::log10(largest_value)) {}
  double darkness(double value) const {
    const double t = (std::log10(value) - (top_log10_ - kDecades)) / kDecades;
    return std::clamp(t, 0.0, 1.0);
  }
  cv::Scalar color(double value) const {
    const double grey = 225.0 * (1.0 - darkness(value));
    return cv::Scalar(grey, grey, grey);
  }
  // A darker rim so that the faintest spots still stand out from the white paper.
  cv::Scalar outline(double value) const {
    const double grey = 0.7 * 225.0 * (1.0 - darkness(value));
    return cv::Scalar(grey, grey, grey);
  }
  int top_decade() const { return static_cast<int>(std::floor(top_log10_ + 1e-9)); }

 private:
  double top_log10_;
};

// The legend: one swatch per decade from the largest value's decade down kDecades.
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

std::string energy_line(const TraceResult& result) {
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

// Largest positive value of `value(beam)` over the beams, or 0.
template <typename Value>
double largest(const std::vector<const ExitBeam*>& beams, Value value) {
  double out = 0.0;
  for (const ExitBeam* b : beams) out = std::max(out, value(*b));
  return out;
}

// Equidistant azimuthal projection about the pole of the hemisphere chosen by
// `upper_hemisphere`; continues past 90 deg so that a polygon straddling the equator
// stays in one piece.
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

const char* const kProjectionNote =
    "equidistant polar projection: radius = angle from the pole (deg), angle = azimuth (deg "
    "from +x toward +y); both discs seen from +z: +x right, +y up";

// ---- screen plot helpers -------------------------------------------------------------

struct PlaneFrame {
  Eigen::Vector3d origin;  // foot of the rig origin on the plane
  Eigen::Vector3d e1;      // rig x projected into the plane (or y when x is along the normal)
  Eigen::Vector3d e2;      // normal x e1: (e1, e2, normal) right-handed, seen from the normal side
  Eigen::Vector2d in_plane(const Eigen::Vector3d& p) const {
    return {(p - origin).dot(e1), (p - origin).dot(e2)};
  }
};

PlaneFrame plane_frame(const Screen& screen) {
  const Eigen::Vector3d n = screen.normal_in_rig.normalized();
  PlaneFrame frame;
  frame.origin = n * n.dot(screen.point_in_rig);
  Eigen::Vector3d seed = Eigen::Vector3d::UnitX();
  if ((seed - seed.dot(n) * n).norm() < 0.1) seed = Eigen::Vector3d::UnitY();
  frame.e1 = (seed - seed.dot(n) * n).normalized();
  frame.e2 = n.cross(frame.e1);
  return frame;
}

// A step of 1, 2 or 5 x 10^k giving about `count` intervals over `span`.
double nice_step(double span, double count) {
  const double raw = span / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

std::string vector_text(const Eigen::Vector3d& v) {
  // Adding 0.0 turns -0 into 0, which reads better.
  return "(" + printf_string("%.3g", v.x() + 0.0) + ", " + printf_string("%.3g", v.y() + 0.0) +
         ", " + printf_string("%.3g", v.z() + 0.0) + ")";
}

std::string tick_text(double value, double step) {
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals,
                std::abs(value) < 1e-12 * step ? 0.0 : value);
  return buffer;
}

// Fills a polygon given in pixels; one that is smaller than a pixel becomes a dot.
void fill_polygon_px(cv::Mat& image, const std::vector<Eigen::Vector2d>& polygon_px,
                     const cv::Scalar& fill, const cv::Scalar& outline) {
  Eigen::Vector2d low = polygon_px.front();
  Eigen::Vector2d high = polygon_px.front();
  for (const auto& p : polygon_px) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  if ((high - low).maxCoeff() < 2.0 || polygon_px.size() < 3) {
    fill_circle(image, 0.5 * (low + high), 1.5, outline);
    return;
  }
  std::vector<cv::Point> points;
  for (const auto& p : polygon_px) points.push_back(fixed_point(p));
  const std::vector<std::vector<cv::Point>> polygons{points};
  cv::fillPoly(image, polygons, fill, cv::LINE_AA, kShiftBits);
  cv::polylines(image, polygons, true, outline, 1, cv::LINE_AA, kShiftBits);
}

std::vector<const ExitBeam*> beams_on_screen(const TraceResult& result) {
  std::vector<const ExitBeam*> out;
  for (const auto& beam : result.exit_beams) {
    if (beam.screen && beam.screen->irradiance_w_per_mm2 > 0 &&
        !beam.screen->polygon_in_rig.empty()) {
      out.push_back(&beam);
    }
  }
  // Faint first, so that bright traces are drawn on top.
  std::sort(out.begin(), out.end(), [](const ExitBeam* a, const ExitBeam* b) {
    return a->screen->irradiance_w_per_mm2 < b->screen->irradiance_w_per_mm2;
  });
  return out;
}

// A trace farther from the screen's foot point than this many times the screen's distance
// from the stone (72 deg off the normal) is left out of the view: grazing beams land
// thousands of mm away and would shrink everything else to a dot.
constexpr double kViewReachPerDistance = 3.0;

bool within_view(const PlaneFrame& frame, const Screen& screen, const ExitBeam& beam) {
  const double distance_mm = std::abs(screen.normal_in_rig.normalized().dot(screen.point_in_rig));
  if (!(distance_mm > 0)) return true;
  for (const auto& p : beam.screen->polygon_in_rig) {
    if (frame.in_plane(p).norm() > kViewReachPerDistance * distance_mm) return false;
  }
  return true;
}

// The plane screen in its own coordinates: equal scale on both axes, ticks in mm. Returns
// how many traces lie outside the view.
int draw_plane_screen(cv::Mat& image, const std::vector<const ExitBeam*>& all_beams,
                      const Screen& screen, const LogShade& shade) {
  const PlaneFrame frame = plane_frame(screen);
  const Eigen::Vector3d n = screen.normal_in_rig.normalized();
  std::vector<const ExitBeam*> beams;
  for (const ExitBeam* beam : all_beams) {
    if (within_view(frame, screen, *beam)) beams.push_back(beam);
  }
  // The laser hole around the screen's intersection with the rig z axis (the laser axis).
  std::optional<Eigen::Vector2d> hole_center;
  if (screen.hole_radius_mm > 0 && std::abs(n.z()) > 1e-12) {
    hole_center = frame.in_plane(Eigen::Vector3d::UnitZ() * (n.dot(screen.point_in_rig) / n.z()));
  }
  Eigen::Vector2d low(0, 0);
  Eigen::Vector2d high(0, 0);
  for (const ExitBeam* beam : beams) {
    for (const auto& p : beam->screen->polygon_in_rig) {
      low = low.cwiseMin(frame.in_plane(p));
      high = high.cwiseMax(frame.in_plane(p));
    }
  }
  if (hole_center) {
    low = low.cwiseMin(*hole_center - Eigen::Vector2d::Constant(screen.hole_radius_mm));
    high = high.cwiseMax(*hole_center + Eigen::Vector2d::Constant(screen.hole_radius_mm));
  }
  Eigen::Vector2d span = (high - low).cwiseMax(1e-3);
  low -= 0.05 * span;
  high += 0.05 * span;
  span = high - low;
  // Plot box in pixels: left, top, right, bottom.
  const double box_left = 80.0;
  const double box_top = 80.0;
  const double box_width = 860.0;
  const double box_height = 520.0;
  const double px_per_mm = std::min(box_width / span.x(), box_height / span.y());
  const Eigen::Vector2d mid = 0.5 * (low + high);
  const Eigen::Vector2d box_mid(box_left + box_width / 2.0, box_top + box_height / 2.0);
  auto to_px = [&](const Eigen::Vector2d& q) {
    return Eigen::Vector2d(box_mid.x() + px_per_mm * (q.x() - mid.x()),
                           box_mid.y() - px_per_mm * (q.y() - mid.y()));
  };
  const Eigen::Vector2d shown_low =
      mid - Eigen::Vector2d(box_width, box_height) / (2.0 * px_per_mm);
  const Eigen::Vector2d shown_high =
      mid + Eigen::Vector2d(box_width, box_height) / (2.0 * px_per_mm);
  const double step =
      nice_step(std::max(shown_high.x() - shown_low.x(), shown_high.y() - shown_low.y()), 10.0);
  for (double a = std::ceil(shown_low.x() / step) * step; a <= shown_high.x(); a += step) {
    const double u = to_px({a, 0}).x();
    cv::line(image, fixed_point({u, box_top}), fixed_point({u, box_top + box_height}), kGrid, 1,
             cv::LINE_AA, kShiftBits);
    put_text(image, tick_text(a, step), {u, box_top + box_height + 14.0}, 0.42, Align::kCenter);
  }
  for (double b = std::ceil(shown_low.y() / step) * step; b <= shown_high.y(); b += step) {
    const double v = to_px({0, b}).y();
    cv::line(image, fixed_point({box_left, v}), fixed_point({box_left + box_width, v}), kGrid, 1,
             cv::LINE_AA, kShiftBits);
    put_text(image, tick_text(b, step), {box_left - 6.0, v}, 0.42, Align::kRight);
  }
  cv::rectangle(image, fixed_point({box_left, box_top}),
                fixed_point({box_left + box_width, box_top + box_height}), kRim, 1, cv::LINE_AA,
                kShiftBits);
  put_text(image, "horizontal: e1 = " + vector_text(frame.e1) + " mm",
           {box_left + box_width / 2.0, box_top + box_height + 36.0}, 0.45, Align::kCenter);
  put_text(image,
           "vertical: e2 = " + vector_text(frame.e2) + " mm, origin " + vector_text(frame.origin) +
               ", seen from the normal side",
           {box_left, box_top - 14.0}, 0.45);
  if (hole_center)
    stroke_circle(image, to_px(*hole_center), screen.hole_radius_mm * px_per_mm, kHole, 1);
  for (const ExitBeam* beam : beams) {
    std::vector<Eigen::Vector2d> polygon_px;
    for (const auto& p : beam->screen->polygon_in_rig)
      polygon_px.push_back(to_px(frame.in_plane(p)));
    fill_polygon_px(image, polygon_px, shade.color(beam->screen->irradiance_w_per_mm2),
                    shade.outline(beam->screen->irradiance_w_per_mm2));
  }
  return static_cast<int>(all_beams.size() - beams.size());
}

// The sphere screen: each trace's vertices in the polar projection of their directions
// from the sphere's centre, in the disc of the trace centroid's hemisphere.
void draw_sphere_screen(cv::Mat& image, const PolarPlotLayout& layout,
                        const std::vector<const ExitBeam*>& beams, const Screen& screen,
                        const LogShade& shade) {
  draw_hemisphere_grids(image, layout);
  for (const ExitBeam* beam : beams) {
    const bool upper = (beam->screen->centroid_in_rig - screen.center_in_rig).z() >= 0.0;
    std::vector<Eigen::Vector2d> polygon_px;
    for (const auto& p : beam->screen->polygon_in_rig) {
      polygon_px.push_back(project(layout, p - screen.center_in_rig, upper));
    }
    fill_polygon_px(image, polygon_px, shade.color(beam->screen->irradiance_w_per_mm2),
                    shade.outline(beam->screen->irradiance_w_per_mm2));
  }
  draw_hemisphere_ring_labels(image, layout);
  put_text(image, kProjectionNote, {20.0, 66.0}, 0.42);
  // The laser hole around the sphere's intersection with the +z axis, angle asin(r / R).
  if (screen.hole_radius_mm > 0) {
    const double hole_rad = std::asin(std::min(1.0, screen.hole_radius_mm / screen.radius_mm));
    stroke_circle(image, layout.upper_center_px, layout.disc_radius_px * hole_rad / (kPi / 2.0),
                  kHole);
  }
}

}  // namespace

Eigen::Vector2d polar_plot_pixel(const PolarPlotLayout& layout, const Eigen::Vector3d& direction) {
  return project(layout, direction, direction.z() >= 0.0);
}

void write_polar_plot_png(const TraceResult& result, const std::string& path) {
  const PolarPlotLayout layout;
  cv::Mat image = blank_image(layout);
  std::vector<const ExitBeam*> beams;
  for (const auto& beam : result.exit_beams) {
    if (beam.flux_w > 0 && beam.direction_in_rig.norm() > 0) beams.push_back(&beam);
  }
  put_text(image,
           std::to_string(result.exit_beams.size()) + " exit beams (" +
               std::to_string(result.beams_created) + " beams created): exit directions",
           {20.0, 20.0}, 0.55);
  put_text(image, energy_line(result), {20.0, 44.0}, 0.5);
  put_text(image, kProjectionNote, {20.0, 66.0}, 0.42);
  draw_hemisphere_grids(image, layout);
  if (beams.empty()) {
    draw_hemisphere_ring_labels(image, layout);
    put_text(image, "no exit beams", {layout.width_px / 2.0, layout.height_px - 20.0}, 0.6,
             Align::kCenter);
    write_png(image, path);
    return;
  }
  const LogShade shade(largest(beams, [](const ExitBeam& b) { return b.flux_w; }));
  const double largest_area_mm2 = largest(beams, [](const ExitBeam& b) { return b.area_mm2; });
  // Faint first, so that bright beams are drawn on top.
  std::sort(beams.begin(), beams.end(),
            [](const ExitBeam* a, const ExitBeam* b) { return a->flux_w < b->flux_w; });
  constexpr double kLargestSpotPx = 14.0;
  constexpr double kSmallestSpotPx = 2.5;
  for (const ExitBeam* beam : beams) {
    // Spot area proportional to the cross-section area: radius ~ sqrt(area).
    const double relative_area =
        largest_area_mm2 > 0 ? std::max(beam->area_mm2, 0.0) / largest_area_mm2 : 1.0;
    const double radius_px = std::max(kSmallestSpotPx, kLargestSpotPx * std::sqrt(relative_area));
    const Eigen::Vector2d at = polar_plot_pixel(layout, beam->direction_in_rig);
    fill_circle(image, at, radius_px, shade.color(beam->flux_w));
    stroke_circle(image, at, radius_px, shade.outline(beam->flux_w));
  }
  draw_hemisphere_ring_labels(image, layout);
  draw_decade_legend(image, shade, {1082.0, 160.0}, "flux", "(W)");
  put_text(image, "spot area ~", {1082.0, 400.0}, 0.42);
  put_text(image, "cross-section", {1082.0, 418.0}, 0.42);
  write_png(image, path);
}

void write_screen_plot_png(const TraceResult& result, const Screen& screen,
                           const std::string& path) {
  const PolarPlotLayout layout;
  cv::Mat image = blank_image(layout);
  const std::vector<const ExitBeam*> beams = beams_on_screen(result);
  const char* kind = screen.kind == Screen::Kind::kPlane    ? "plane"
                     : screen.kind == Screen::Kind::kSphere ? "sphere"
                                                            : "far";
  put_text(image,
           std::to_string(beams.size()) + " of " + std::to_string(result.exit_beams.size()) +
               " exit beams on the " + kind + " screen" +
               (screen.kind == Screen::Kind::kSphere ? ", directions from its centre" : "") +
               (screen.hole_radius_mm > 0
                    ? printf_string(" (laser hole %.3g mm, red)", screen.hole_radius_mm)
                    : ""),
           {20.0, 20.0}, 0.55);
  put_text(image, energy_line(result), {20.0, 44.0}, 0.5);
  if (beams.empty() || screen.kind == Screen::Kind::kFar) {
    put_text(image,
             screen.kind == Screen::Kind::kFar ? "a far screen has no traces: see the polar plot"
                                               : "no exit beam reaches the screen",
             {layout.width_px / 2.0, layout.height_px / 2.0}, 0.7, Align::kCenter);
    write_png(image, path);
    return;
  }
  const LogShade shade(
      largest(beams, [](const ExitBeam& b) { return b.screen->irradiance_w_per_mm2; }));
  if (screen.kind == Screen::Kind::kPlane) {
    const int outside = draw_plane_screen(image, beams, screen, shade);
    if (outside > 0) {
      put_text(image, std::to_string(outside) + " traces beyond 3x the screen distance not shown",
               {layout.width_px - 20.0, layout.height_px - 16.0}, 0.42, Align::kRight);
    }
  } else {
    draw_sphere_screen(image, layout, beams, screen, shade);
  }
  draw_decade_legend(image, shade, {screen.kind == Screen::Kind::kPlane ? 1000.0 : 1082.0, 160.0},
                     "irradiance", "(W/mm2)");
  write_png(image, path);
}

}  // namespace facetlab::cli
