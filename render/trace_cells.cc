#include "render/trace_cells.h"

#include <algorithm>

namespace facetlab::render {

using Eigen::Vector2d;
using Eigen::Vector3d;
using rig::Camera;
using rig::PinholeCamera;
using rig::Rig;

namespace {

// Cells per triangle side at most: a trace larger than this many cells across is drawn
// with larger cells (still exact in energy; the density is uniform per cell).
constexpr int kMaxCellsPerSide = 1024;
// Subdivision's limits (trace_cells.h): cells per side of a leaf grid, halvings of a part
// that cannot be projected, halvings at most.
constexpr int kLeafCellsPerSide = 64;
constexpr int kMaxUnprojectableDepth = 8;
constexpr int kMaxDepth = 16;

CellGrid cell_grid(const Subdivision& s, const std::array<Vector3d, 3>& t, double energy_w, int n) {
  CellGrid grid;
  grid.n = n;
  grid.energy_per_cell_w = energy_w / (static_cast<double>(n) * n);
  grid.points.reserve(static_cast<size_t>(n + 1) * (n + 2) / 2);
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n - i; ++j) {
      const Vector3d point = t[0] + (t[1] - t[0]) * (static_cast<double>(i) / n) +
                             (t[2] - t[0]) * (static_cast<double>(j) / n);
      grid.points.push_back(image_point(s.rig, s.projector, s.source, point));
    }
  }
  return grid;
}

bool all_on_one_side_outside(const std::array<ImagedPoint, 3>& corners,
                             const Eigen::AlignedBox2d& box) {
  for (int axis = 0; axis < 2; ++axis) {
    bool below = true;
    bool above = true;
    for (const ImagedPoint& c : corners) {
      below = below && c.xy[axis] < box.min()[axis];
      above = above && c.xy[axis] > box.max()[axis];
    }
    if (below || above) return true;
  }
  return false;
}

}  // namespace

TraceSource trace_source(const forward::ExitBeam& beam) {
  TraceSource source;
  if (beam.cross_section_in_rig.size() >= 3) {
    source.polygon = beam.cross_section_in_rig;
    source.carry = true;
    source.direction = beam.direction_in_rig;
  } else {
    source.polygon = beam.screen->polygon_in_rig;
  }
  return source;
}

Projector::Projector(const Rig& rig)
    : camera_(rig::pinhole_camera(rig.camera)),
      camera_from_rig_(rig.camera.rig_from_camera_rotation.transpose()),
      camera_centre_(rig.camera.rig_from_camera_translation_mm) {
  constexpr double kMaxRadius = 20.0;  // normalised: 87 degrees off the axis
  constexpr int kSteps = 200000;
  fold_radius2_ = kMaxRadius * kMaxRadius;
  for (int k = 1; k <= kSteps; ++k) {
    const double r = kMaxRadius * k / kSteps;
    if (!(rig::radial_slope(camera_.distortion, r * r) > 0.0)) {
      const double last = kMaxRadius * (k - 1) / kSteps;
      fold_radius2_ = last * last;
      break;
    }
  }
}

ImagedPoint image_point(const Rig& rig, const Projector& projector, const TraceSource& source,
                        const Vector3d& point) {
  ImagedPoint out;
  Vector3d on_screen = point;
  if (source.carry &&
      !rig::screen_point_from_ray<double>(rig.screen, point, source.direction, &on_screen)) {
    return out;
  }
  Vector2d xy;
  Vector2d pixel;
  if (!projector.project(on_screen, &xy, &pixel)) return out;
  out.pixel = pixel;
  out.xy = xy;
  out.screen = on_screen;
  return out;
}

std::optional<Eigen::AlignedBox2d> view_box(const Camera& camera, int radius_px) {
  const PinholeCamera<double> pinhole = rig::pinhole_camera(camera);
  const double u_lo = -radius_px - 1.5;
  const double v_lo = -radius_px - 1.5;
  const double u_hi = camera.width_px + radius_px + 0.5;
  const double v_hi = camera.height_px + radius_px + 0.5;
  Eigen::AlignedBox2d box;
  constexpr int kSamples = 256;
  for (int k = 0; k <= kSamples; ++k) {
    const double f = static_cast<double>(k) / kSamples;
    for (const Vector2d& pixel :
         {Vector2d(u_lo + f * (u_hi - u_lo), v_lo), Vector2d(u_lo + f * (u_hi - u_lo), v_hi),
          Vector2d(u_lo, v_lo + f * (v_hi - v_lo)), Vector2d(u_hi, v_lo + f * (v_hi - v_lo))}) {
      Vector3d ray;
      if (!rig::camera_ray_from_pixel(pinhole, pixel, &ray)) return std::nullopt;
      box.extend(Vector2d(ray.x(), ray.y()));
    }
  }
  const Vector2d margin = 0.02 * box.sizes();
  box.min() -= margin;
  box.max() += margin;
  return box;
}

void subdivide(Subdivision& s, const std::array<Vector3d, 3>& t, double energy_w, int depth) {
  std::array<ImagedPoint, 3> corners;
  bool projected = true;
  for (int k = 0; k < 3; ++k) {
    corners[k] = image_point(s.rig, s.projector, s.source, t[k]);
    projected = projected && corners[k].projected();
  }
  if (projected && s.view && all_on_one_side_outside(corners, *s.view)) {
    s.outside_w += energy_w;
    return;
  }
  double longest_px = 0;
  if (projected) {
    for (int k = 0; k < 3; ++k) {
      longest_px = std::max(longest_px, (corners[k].pixel - corners[(k + 1) % 3].pixel).norm());
    }
    const int n = static_cast<int>(std::ceil(longest_px / s.max_cell_px));
    if (n <= kLeafCellsPerSide || depth >= kMaxDepth) {
      s.leaves.push_back(cell_grid(s, t, energy_w, std::clamp(n, 1, kMaxCellsPerSide)));
      return;
    }
  } else if (depth >= kMaxUnprojectableDepth) {
    s.outside_w += energy_w;
    return;
  }
  // Four halves-of-sides triangles of equal area.
  const Vector3d m01 = 0.5 * (t[0] + t[1]);
  const Vector3d m12 = 0.5 * (t[1] + t[2]);
  const Vector3d m20 = 0.5 * (t[2] + t[0]);
  const double quarter = 0.25 * energy_w;
  subdivide(s, {t[0], m01, m20}, quarter, depth + 1);
  subdivide(s, {m01, t[1], m12}, quarter, depth + 1);
  subdivide(s, {m20, m12, t[2]}, quarter, depth + 1);
  subdivide(s, {m01, m12, m20}, quarter, depth + 1);
}

double triangle_area_mm2(const std::array<Vector3d, 3>& t) {
  return 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm();
}

}  // namespace facetlab::render
