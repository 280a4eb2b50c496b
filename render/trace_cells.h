#pragma once

// A trace's cross-section cut into cells small enough in the image, each carried to the
// rig's screen and projected through the camera (render/photo_renderer.h).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "forward/trace_result.h"
#include "rig/rig.h"

namespace facetlab::render {

// The polygon with uniform irradiance that is drawn, and how its points reach the screen:
// the exit cross-section carried along the beam (exact for any screen), or the screen
// polygon itself when the beam has no cross-section recorded.
struct TraceSource {
  std::vector<Eigen::Vector3d> polygon;
  bool carry = false;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

TraceSource trace_source(const forward::ExitBeam& beam);

// The rig's screen -> pixel map (pixel_from_screen_point) with its lens-fold test done
// once: the largest normalised radius^2 up to which the radial map keeps rising, found
// on a fine grid, instead of 32 slope samples per point. Inside the fold both agree
// (the per-point test samples the same slope); the renderer projects millions of points.
class Projector {
 public:
  explicit Projector(const rig::Rig& rig);
  // Normalised coordinates and pixel of a point; false behind the camera or past the fold.
  bool project(const Eigen::Vector3d& point_in_rig, Eigen::Vector2d* xy,
               Eigen::Vector2d* pixel) const {
    const Eigen::Vector3d p = camera_from_rig_ * (point_in_rig - camera_centre_);
    if (!(p.z() > 0.0)) return false;
    *xy = Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
    if (!(xy->squaredNorm() < fold_radius2_)) return false;
    *pixel = rig::pixel_from_normalised(camera_, *xy);
    return true;
  }

 private:
  rig::PinholeCamera<double> camera_;
  Eigen::Matrix3d camera_from_rig_;
  Eigen::Vector3d camera_centre_;
  double fold_radius2_ = 0.0;
};

// A point of the source polygon where it lands on the screen and in the image.
struct ImagedPoint {
  static constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector2d pixel = Eigen::Vector2d(kNan, kNan);  // NaN when it cannot be projected
  Eigen::Vector2d xy = Eigen::Vector2d(kNan, kNan);  // normalised image coordinates (undistorted)
  Eigen::Vector3d screen = Eigen::Vector3d::Zero();
  bool projected() const { return std::isfinite(pixel.x()); }
};

ImagedPoint image_point(const rig::Rig& rig, const Projector& projector, const TraceSource& source,
                        const Eigen::Vector3d& point);

// One fan triangle of the source polygon cut into n x n equal cells (a barycentric grid
// of (n+1)(n+2)/2 points, imaged).
struct CellGrid {
  int n = 1;
  double energy_per_cell_w = 0.0;
  std::vector<ImagedPoint> points;
  const ImagedPoint& at(int i, int j) const {
    // Row i holds n + 1 - i points; rows before it hold sum_{r<i} (n + 1 - r).
    return points[static_cast<size_t>(i * (n + 1) - i * (i - 1) / 2 + j)];
  }
};

// The rectangle of normalised image coordinates (x/z, y/z) that holds every point seen by
// the image and the kernel radius around it: the bounding box of that region's undistorted
// border, widened by 2% (carried to a sphere, a triangle's sides bow slightly). None when
// part of the border lies past the lens's fold: then nothing is culled.
std::optional<Eigen::AlignedBox2d> view_box(const rig::Camera& camera, int radius_px);

// Cuts a source triangle into leaf grids of at most 64 cells of <= max_cell_px per side in
// the image, dropping the parts that image outside the view box (their energy is counted
// outside) and, past 8 halvings, parts that cannot be projected at all (behind the camera or
// past the lens's fold).
struct Subdivision {
  const rig::Rig& rig;
  const Projector& projector;
  const TraceSource& source;
  double max_cell_px;
  const std::optional<Eigen::AlignedBox2d>& view;
  std::vector<CellGrid> leaves;
  double outside_w = 0.0;
};

void subdivide(Subdivision& s, const std::array<Eigen::Vector3d, 3>& t, double energy_w, int depth);

double triangle_area_mm2(const std::array<Eigen::Vector3d, 3>& t);

// The cells of a grid, as triples of grid points: the upward cells (i,j),(i+1,j),(i,j+1)
// and the downward ones (i+1,j),(i+1,j+1),(i,j+1); all have the same source area.
template <typename Visit>
void for_each_cell(const CellGrid& grid, Visit visit) {
  const int n = grid.n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n - i; ++j) {
      visit(grid.at(i, j), grid.at(i + 1, j), grid.at(i, j + 1));
      if (i + j + 1 < n) visit(grid.at(i + 1, j), grid.at(i + 1, j + 1), grid.at(i, j + 1));
    }
  }
}

}  // namespace facetlab::render
