#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "tools/plot_drawing.h"
#include "tools/polar_plot.h"
#include "util/math.h"

namespace facetlab::cli {
namespace {

using forward::ExitBeam;
using forward::Screen;
using forward::TraceResult;
using plot::Align;
using plot::blank_image;
using plot::draw_decade_legend;
using plot::draw_hemisphere_grids;
using plot::draw_hemisphere_ring_labels;
using plot::energy_line;
using plot::fill_circle;
using plot::fixed_point;
using plot::kGrid;
using plot::kHole;
using plot::kInk;
using plot::kProjectionNote;
using plot::kRim;
using plot::kShiftBits;
using plot::largest;
using plot::LogShade;
using plot::printf_string;
using plot::project;
using plot::put_text;
using plot::stroke_circle;
using plot::write_png;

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
