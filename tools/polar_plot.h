#pragma once

// The plots of a forward trace: the polar plot of the exit directions (tools/polar_plot.cc)
// and the plot of the traces on the screen (tools/screen_plot.cc).

#include <Eigen/Core>
#include <string>

#include "forward/scene.h"
#include "forward/trace_result.h"

namespace facetlab::cli {

// Where the two discs of the polar plot lie in its image (pixels, OpenCV convention: the
// centre of the top-left pixel is (0, 0), v grows downward).
struct PolarPlotLayout {
  int width_px = 1200;
  int height_px = 650;
  double disc_radius_px = 225.0;                  // 90 deg from the pole
  Eigen::Vector2d upper_center_px{262.0, 370.0};  // directions with z >= 0
  Eigen::Vector2d lower_center_px{818.0, 370.0};  // directions with z < 0
};

// Equidistant azimuthal projection of a unit direction (rig frame) as in thesis Fig. 4.4: the
// disc of its hemisphere (upper for z >= 0), radius proportional to the angle from that
// hemisphere's pole (+z or -z; 90 deg at disc_radius_px), polar angle = azimuth atan2(y, x).
// Both discs are seen from +z (from the laser): +x to the right, +y up.
Eigen::Vector2d polar_plot_pixel(const PolarPlotLayout& layout, const Eigen::Vector3d& direction);

// Thesis ch. 4.4 / Fig. 4.4: the exit directions of `result` in two discs (upper and lower
// hemisphere). Each exit beam is a filled spot whose area grows with its cross-section
// area and whose darkness grows with log10(flux) over the 6 decades below the brightest;
// rings every 15 deg, spokes every 45 deg, a flux legend and the energy balance in the
// title. Written atomically as PNG.
void write_polar_plot_png(const forward::TraceResult& result, const std::string& path);

// The exit beams' traces on the scene's screen, each trace polygon filled with a darkness
// that grows with log10(irradiance). A plane screen is drawn in its own coordinates (mm,
// seen from the side its normal points to); a sphere screen in the polar projection of the
// directions from its centre. Written atomically as PNG.
void write_screen_plot_png(const forward::TraceResult& result, const forward::Screen& screen,
                           const std::string& path);

}  // namespace facetlab::cli
