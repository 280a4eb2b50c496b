#include "tools/polar_plot.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tools/plot_drawing.h"

namespace facetlab::cli {

using forward::ExitBeam;
using forward::TraceResult;
using plot::Align;
using plot::put_text;

Eigen::Vector2d polar_plot_pixel(const PolarPlotLayout& layout, const Eigen::Vector3d& direction) {
  return plot::project(layout, direction, direction.z() >= 0.0);
}

void write_polar_plot_png(const TraceResult& result, const std::string& path) {
  const PolarPlotLayout layout;
  cv::Mat image = plot::blank_image(layout);
  std::vector<const ExitBeam*> beams;
  for (const auto& beam : result.exit_beams) {
    if (beam.flux_w > 0 && beam.direction_in_rig.norm() > 0) beams.push_back(&beam);
  }
  put_text(image,
           std::to_string(result.exit_beams.size()) + " exit beams (" +
               std::to_string(result.beams_created) + " beams created): exit directions",
           {20.0, 20.0}, 0.55);
  put_text(image, plot::energy_line(result), {20.0, 44.0}, 0.5);
  put_text(image, plot::kProjectionNote, {20.0, 66.0}, 0.42);
  plot::draw_hemisphere_grids(image, layout);
  if (beams.empty()) {
    plot::draw_hemisphere_ring_labels(image, layout);
    put_text(image, "no exit beams", {layout.width_px / 2.0, layout.height_px - 20.0}, 0.6,
             Align::kCenter);
    plot::write_png(image, path);
    return;
  }
  const plot::LogShade shade(plot::largest(beams, [](const ExitBeam& b) { return b.flux_w; }));
  const double largest_area_mm2 =
      plot::largest(beams, [](const ExitBeam& b) { return b.area_mm2; });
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
    plot::fill_circle(image, at, radius_px, shade.color(beam->flux_w));
    plot::stroke_circle(image, at, radius_px, shade.outline(beam->flux_w));
  }
  plot::draw_hemisphere_ring_labels(image, layout);
  plot::draw_decade_legend(image, shade, {1082.0, 160.0}, "flux", "(W)");
  put_text(image, "spot area ~", {1082.0, 400.0}, 0.42);
  put_text(image, "cross-section", {1082.0, 418.0}, 0.42);
  plot::write_png(image, path);
}

}  // namespace facetlab::cli
