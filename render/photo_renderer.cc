#include "render/photo_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "util/error.h"

namespace facetlab::render {

using rig::Camera;
using rig::camera_ray_from_pixel;
using rig::in_screen_hole;
using rig::pinhole_camera;
using rig::PinholeCamera;
using rig::pixel_from_normalised;
using rig::pixel_from_screen_point;
using rig::pixel_in_image;
using rig::radial_slope;
using rig::Rig;
using rig::screen_hole_center_in_rig;
using rig::screen_point_from_pixel;
using rig::screen_point_from_ray;
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Cells per triangle side at most: a trace larger than this many cells across is drawn
// with larger cells (still exact in energy; the density is uniform per cell).
constexpr int kMaxCellsPerSide = 1024;

// Discrete Gaussian: the normal distribution integrated over each pixel, truncated at
// radius ceil(4 sigma) and scaled to sum 1, so blurring moves energy but never loses it.
std::vector<double> gaussian_kernel(double sigma_px) {
  if (!(sigma_px > 0)) return {1.0};
  const int radius = static_cast<int>(std::ceil(4.0 * sigma_px));
  std::vector<double> kernel(2 * radius + 1);
  const double scale = 1.0 / (std::sqrt(2.0) * sigma_px);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) {
    const double weight = 0.5 * (std::erf((i + 0.5) * scale) - std::erf((i - 0.5) * scale));
    kernel[i + radius] = weight;
    sum += weight;
  }
  for (double& weight : kernel) weight /= sum;
  return kernel;
}

// A trace's own energy buffer: pixels [u0, u0 + width) x [v0, v0 + height).
struct LocalBuffer {
  int u0 = 0;
  int v0 = 0;
  int width = 0;
  int height = 0;
  std::vector<double> energy;
  double& at(int u, int v) { return energy[static_cast<size_t>(v - v0) * width + (u - u0)]; }
  bool contains(int u, int v) const {
    return u >= u0 && u < u0 + width && v >= v0 && v < v0 + height;
  }
};

// Puts a cell's energy at its centroid, shared among the four nearest pixel centres with
// bilinear weights. The weights reproduce the centroid exactly (sum w_k x_k = x), so the
// image's energy centroid is that of the cells: no pixel-locking bias, unlike box
// coverage, whose bias no later blur can remove. For cells of <= 1 px the extra
// smoothing (a tent of one pixel) is below the screen's own blur. Returns what landed
// inside the buffer.
double splat(const Vector2d& centroid, double energy, LocalBuffer* buffer) {
  const double u_floor = std::floor(centroid.x());
  const double v_floor = std::floor(centroid.y());
  const double fu = centroid.x() - u_floor;
  const double fv = centroid.y() - v_floor;
  const int u = static_cast<int>(u_floor);
  const int v = static_cast<int>(v_floor);
  const std::array<double, 4> weights = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv,
                                         fu * fv};
  const std::array<int, 4> du = {0, 1, 0, 1};
  const std::array<int, 4> dv = {0, 0, 1, 1};
  double landed = 0;
  for (int k = 0; k < 4; ++k) {
    if (weights[k] == 0.0 || !buffer->contains(u + du[k], v + dv[k])) continue;
    const double part = energy * weights[k];
    buffer->at(u + du[k], v + dv[k]) += part;
    landed += part;
  }
  return landed;
}

// Separable blur in place; what the kernel carries past the buffer's edge is dropped (the
// buffer reaches past the trace by the kernel radius except where it stops at the image
// margin, beyond which nothing can blur back into the image).
void blur_buffer(const std::vector<double>& kernel, LocalBuffer* buffer) {
  const int radius = static_cast<int>(kernel.size() / 2);
  if (radius == 0 || buffer->energy.empty()) return;
  std::vector<double> temp(buffer->energy.size(), 0.0);
  const int w = buffer->width;
  const int h = buffer->height;
  for (int v = 0; v < h; ++v) {
    const double* in = &buffer->energy[static_cast<size_t>(v) * w];
    double* out = &temp[static_cast<size_t>(v) * w];
    for (int u = 0; u < w; ++u) {
      if (in[u] == 0.0) continue;
      for (int k = -radius; k <= radius; ++k) {
        const int target = u + k;
        if (target >= 0 && target < w) out[target] += in[u] * kernel[k + radius];
      }
    }
  }
  std::fill(buffer->energy.begin(), buffer->energy.end(), 0.0);
  for (int v = 0; v < h; ++v) {
    const double* in = &temp[static_cast<size_t>(v) * w];
    for (int k = -radius; k <= radius; ++k) {
      const int target = v + k;
      if (target < 0 || target >= h) continue;
      double* out = &buffer->energy[static_cast<size_t>(target) * w];
      const double weight = kernel[k + radius];
      for (int u = 0; u < w; ++u) out[u] += in[u] * weight;
    }
  }
}

// ---- A trace's cross-section as cells in the image. ----

// The polygon with uniform irradiance that is drawn, and how its points reach the screen:
// the exit cross-section carried along the beam (exact for any screen), or the screen
// polygon itself when the beam has no cross-section recorded.
struct TraceSource {
  std::vector<Vector3d> polygon;
  bool carry = false;
  Vector3d direction = Vector3d::UnitZ();
};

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

// The rig's screen -> pixel map (pixel_from_screen_point) with its lens-fold test done
// once: the largest normalised radius^2 up to which the radial map keeps rising, found
// on a fine grid, instead of 32 slope samples per point. Inside the fold both agree
// (the per-point test samples the same slope); the renderer projects millions of points.
class Projector {
 public:
  explicit Projector(const Rig& rig)
      : camera_(pinhole_camera(rig.camera)),
        camera_from_rig_(rig.camera.rig_from_camera_rotation.transpose()),
        camera_centre_(rig.camera.rig_from_camera_translation_mm) {
    constexpr double kMaxRadius = 20.0;  // normalised: 87 degrees off the axis
    constexpr int kSteps = 200000;
    fold_radius2_ = kMaxRadius * kMaxRadius;
    for (int k = 1; k <= kSteps; ++k) {
      const double r = kMaxRadius * k / kSteps;
      if (!(radial_slope(camera_.distortion, r * r) > 0.0)) {
        const double last = kMaxRadius * (k - 1) / kSteps;
        fold_radius2_ = last * last;
        break;
      }
    }
  }
  // Normalised coordinates and pixel of a point; false behind the camera or past the fold.
  bool project(const Vector3d& point_in_rig, Vector2d* xy, Vector2d* pixel) const {
    const Vector3d p = camera_from_rig_ * (point_in_rig - camera_centre_);
    if (!(p.z() > 0.0)) return false;
    *xy = Vector2d(p.x() / p.z(), p.y() / p.z());
    if (!(xy->squaredNorm() < fold_radius2_)) return false;
    *pixel = pixel_from_normalised(camera_, *xy);
    return true;
  }

 private:
  PinholeCamera<double> camera_;
  Eigen::Matrix3d camera_from_rig_;
  Vector3d camera_centre_;
  double fold_radius2_ = 0.0;
};

struct ImagedPoint {
  Vector2d pixel = Vector2d(kNan, kNan);  // NaN when it cannot be projected
  Vector2d xy = Vector2d(kNan, kNan);     // normalised image coordinates (undistorted)
  Vector3d screen = Vector3d::Zero();
  bool projected() const { return std::isfinite(pixel.x()); }
};

ImagedPoint image_point(const Rig& rig, const Projector& projector, const TraceSource& source,
                        const Vector3d& point) {
  ImagedPoint out;
  Vector3d on_screen = point;
  if (source.carry &&
      !screen_point_from_ray<double>(rig.screen, point, source.direction, &on_screen)) {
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
std::optional<Eigen::AlignedBox2d> view_box(const Camera& camera, int radius_px) {
  const PinholeCamera<double> pinhole = pinhole_camera(camera);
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
      if (!camera_ray_from_pixel(pinhole, pixel, &ray)) return std::nullopt;
      box.extend(Vector2d(ray.x(), ray.y()));
    }
  }
  const Vector2d margin = 0.02 * box.sizes();
  box.min() -= margin;
  box.max() += margin;
  return box;
}

// Cuts a source triangle into leaf grids of at most kLeafCellsPerSide cells of
// <= max_cell_px per side in the image, dropping the parts that image outside the view
// box (their energy is counted outside) and, past kMaxUnprojectableDepth halvings, parts
// that cannot be projected at all (behind the camera or past the lens's fold).
constexpr int kLeafCellsPerSide = 64;
constexpr int kMaxUnprojectableDepth = 8;
constexpr int kMaxDepth = 16;

struct Subdivision {
  const Rig& rig;
  const Projector& projector;
  const TraceSource& source;
  double max_cell_px;
  const std::optional<Eigen::AlignedBox2d>& view;
  std::vector<CellGrid> leaves;
  double outside_w = 0.0;
};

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

struct TraceAccumulator {
  RenderedTrace* trace;
  cv::Mat* flux_w;
  const cv::Mat* mask;
};

void render_trace(const Rig& rig, const Projector& projector,
                  const std::optional<Eigen::AlignedBox2d>& view, const forward::ExitBeam& beam,
                  const RenderOptions& options, const std::vector<double>& kernel,
                  const TraceAccumulator& out) {
  RenderedTrace& trace = *out.trace;
  const TraceSource source = trace_source(beam);
  if (source.polygon.size() < 3) {
    trace.outside_w = trace.flux_w;
    return;
  }
  // Fan triangles of the (convex) polygon and their share of the flux.
  std::vector<std::array<Vector3d, 3>> triangles;
  double total_area = 0;
  for (size_t k = 1; k + 1 < source.polygon.size(); ++k) {
    triangles.push_back({source.polygon[0], source.polygon[k], source.polygon[k + 1]});
    total_area += triangle_area_mm2(triangles.back());
  }
  if (!(total_area > 0)) {
    trace.outside_w = trace.flux_w;
    return;
  }
  Subdivision subdivision{rig, projector, source, options.max_cell_px, view, {}, 0.0};
  for (const auto& t : triangles) {
    subdivide(subdivision, t, trace.flux_w * triangle_area_mm2(t) / total_area, 0);
  }
  const std::vector<CellGrid>& grids = subdivision.leaves;
  Vector2d lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vector2d hi = -lo;
  for (const CellGrid& grid : grids) {
    for (const ImagedPoint& p : grid.points) {
      if (!p.projected()) continue;
      lo = lo.cwiseMin(p.pixel);
      hi = hi.cwiseMax(p.pixel);
    }
  }
  const int radius = static_cast<int>(kernel.size() / 2);
  const int width = rig.camera.width_px;
  const int height = rig.camera.height_px;
  LocalBuffer buffer;
  if (lo.x() <= hi.x()) {
    // The trace's box and the kernel radius around it, within the image and the kernel
    // radius around it (nothing farther out can blur back in).
    const double far = 1e7;  // keeps the conversions to int defined for wild pixels
    // (+1: a splat reaches the pixel after its centroid's floor.)
    buffer.u0 = std::max(-radius, static_cast<int>(std::floor(std::max(lo.x(), -far))) - radius);
    buffer.v0 = std::max(-radius, static_cast<int>(std::floor(std::max(lo.y(), -far))) - radius);
    const int u1 = std::min(width - 1 + radius,
                            static_cast<int>(std::floor(std::min(hi.x(), far))) + 1 + radius);
    const int v1 = std::min(height - 1 + radius,
                            static_cast<int>(std::floor(std::min(hi.y(), far))) + 1 + radius);
    buffer.width = std::max(0, u1 - buffer.u0 + 1);
    buffer.height = std::max(0, v1 - buffer.v0 + 1);
    buffer.energy.assign(static_cast<size_t>(buffer.width) * buffer.height, 0.0);
  }
  for (const CellGrid& grid : grids) {
    const double e = grid.energy_per_cell_w;
    for_each_cell(grid, [&](const ImagedPoint& a, const ImagedPoint& b, const ImagedPoint& c) {
      if (!a.projected() || !b.projected() || !c.projected()) return;  // stays "outside"
      if (in_screen_hole(rig.screen, (a.screen + b.screen + c.screen) / 3.0)) {
        trace.hole_w += e;
        return;
      }
      if (buffer.width > 0 && buffer.height > 0) {
        splat((a.pixel + b.pixel + c.pixel) / 3.0, e, &buffer);
      }
    });
  }
  blur_buffer(kernel, &buffer);
  double sum_u = 0;
  double sum_v = 0;
  for (int v = buffer.v0; v < buffer.v0 + buffer.height; ++v) {
    if (v < 0 || v >= height) continue;
    double* row = out.flux_w->ptr<double>(v);
    const std::uint8_t* mask_row = out.mask->empty() ? nullptr : out.mask->ptr<std::uint8_t>(v);
    for (int u = std::max(0, buffer.u0); u < std::min(width, buffer.u0 + buffer.width); ++u) {
      const double e = buffer.at(u, v);
      if (e == 0.0) continue;
      if (mask_row && mask_row[u] == 0) {
        trace.masked_w += e;
        continue;
      }
      row[u] += e;
      trace.image_w += e;
      sum_u += e * u;
      sum_v += e * v;
    }
  }
  // Everything not in the image, the hole or the mask left the image (or its cells could
  // not be projected): the balance closes by construction, and the tests check the image
  // part independently.
  trace.outside_w = trace.flux_w - trace.image_w - trace.hole_w - trace.masked_w;
  if (trace.image_w > 0) trace.pixel = Vector2d(sum_u / trace.image_w, sum_v / trace.image_w);
}

bool visible_at(const Rig& rig, const cv::Mat& mask, const Vector2d& pixel) {
  if (!pixel_in_image(rig.camera, pixel)) return false;
  const int u = static_cast<int>(std::floor(pixel.x() + 0.5));
  const int v = static_cast<int>(std::floor(pixel.y() + 0.5));
  if (!mask.empty() && mask.at<std::uint8_t>(v, u) == 0) return false;
  const std::optional<Vector3d> point = screen_point_from_pixel(rig, pixel);
  return point && !in_screen_hole(rig.screen, *point);
}

bool sees_open_screen(const Rig& rig, int u, int v) {
  const std::optional<Vector3d> point = screen_point_from_pixel(rig, Vector2d(u, v));
  return point && !in_screen_hole(rig.screen, *point);
}

}  // namespace

void validate_render_options(const RenderOptions& options, const Camera& camera) {
  auto require = [](bool ok, const std::string& field, const std::string& problem) {
    if (!ok) throw InputError(located("render", field, problem));
  };
  require(std::isfinite(options.blur_sigma_px) && options.blur_sigma_px >= 0 &&
              options.blur_sigma_px <= 200,
          "blur_sigma_px", "must lie in [0, 200] px");
  require(std::isfinite(options.max_cell_px) && options.max_cell_px >= 0.05 &&
              options.max_cell_px <= 100,
          "max_cell_px", "must lie in [0.05, 100] px");
  require(std::isfinite(options.ambient_e_per_px) && options.ambient_e_per_px >= 0,
          "ambient_e_per_px", "must be >= 0 electrons");
  require(options.mask.empty() ||
              (options.mask.type() == CV_8U && options.mask.cols == camera.width_px &&
               options.mask.rows == camera.height_px),
          "mask",
          "must be an 8-bit single-channel image of the camera's size " +
              std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px));
}

cv::Mat visible_screen_mask(const Rig& rig, const cv::Mat& mask) {
  const int width = rig.camera.width_px;
  const int height = rig.camera.height_px;
  cv::Mat out(height, width, CV_8U, cv::Scalar(0));
  // Decide blocks of kBlock x kBlock pixels by their corners; blocks whose corners differ
  // and those near the hole's image are decided pixel by pixel.
  constexpr int kBlock = 16;
  cv::Rect hole_box;
  if (const auto centre = screen_hole_center_in_rig(rig.screen);
      centre && rig.screen.hole_radius_mm > 0) {
    // The hole's rim in the image: points around the hole centre on the screen.
    const Vector3d normal = rig.screen.kind == forward::Screen::Kind::kPlane
                                ? rig.screen.normal_in_rig
                                : Vector3d((*centre - rig.screen.center_in_rig).normalized());
    const Vector3d e1 = normal.unitOrthogonal();
    const Vector3d e2 = normal.cross(e1);
    Vector2d lo(1e18, 1e18);
    Vector2d hi = -lo;
    for (int k = 0; k < 64; ++k) {
      const double angle = 2 * M_PI * k / 64;
      const Vector3d rim =
          *centre + 1.2 * rig.screen.hole_radius_mm * (std::cos(angle) * e1 + std::sin(angle) * e2);
      if (const auto pixel = pixel_from_screen_point(rig, rim)) {
        lo = lo.cwiseMin(*pixel);
        hi = hi.cwiseMax(*pixel);
      }
    }
    if (lo.x() <= hi.x()) {
      hole_box = cv::Rect(cv::Point(static_cast<int>(std::max(-1e6, lo.x())) - 2,
                                    static_cast<int>(std::max(-1e6, lo.y())) - 2),
                          cv::Point(static_cast<int>(std::min(1e6, hi.x())) + 3,
                                    static_cast<int>(std::min(1e6, hi.y())) + 3));
    }
  }
  for (int v0 = 0; v0 < height; v0 += kBlock) {
    const int v1 = std::min(height - 1, v0 + kBlock - 1);
    for (int u0 = 0; u0 < width; u0 += kBlock) {
      const int u1 = std::min(width - 1, u0 + kBlock - 1);
      const bool a = sees_open_screen(rig, u0, v0);
      const bool uniform = a == sees_open_screen(rig, u1, v0) &&
                           a == sees_open_screen(rig, u0, v1) &&
                           a == sees_open_screen(rig, u1, v1) &&
                           (cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1) & hole_box).empty();
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const bool open = uniform ? a : sees_open_screen(rig, u, v);
          out.at<std::uint8_t>(v, u) = open ? 1 : 0;
        }
      }
    }
  }
  if (!mask.empty()) out.setTo(0, mask == 0);
  return out;
}

RenderedLight render_light(const Rig& rig, const forward::TraceResult& result,
                           const RenderOptions& options) {
  validate_render_options(options, rig.camera);
  RenderedLight light;
  light.flux_w = cv::Mat(rig.camera.height_px, rig.camera.width_px, CV_64F, cv::Scalar(0));
  const std::vector<double> kernel = gaussian_kernel(options.blur_sigma_px);
  const Projector projector(rig);
  const std::optional<Eigen::AlignedBox2d> view =
      view_box(rig.camera, static_cast<int>(kernel.size() / 2));
  for (size_t index = 0; index < result.exit_beams.size(); ++index) {
    const forward::ExitBeam& beam = result.exit_beams[index];
    RenderedTrace trace;
    trace.exit_beam = static_cast<int>(index);
    trace.flux_w = beam.flux_w;
    trace.on_screen = beam.screen.has_value();
    if (trace.on_screen) {
      render_trace(rig, projector, view, beam, options, kernel,
                   {&trace, &light.flux_w, &options.mask});
      trace.visible = trace.pixel && visible_at(rig, options.mask, *trace.pixel);
      light.totals.screen_w += trace.flux_w;
      light.totals.image_w += trace.image_w;
      light.totals.outside_w += trace.outside_w;
      light.totals.hole_w += trace.hole_w;
      light.totals.masked_w += trace.masked_w;
    } else {
      light.totals.not_on_screen_w += trace.flux_w;
    }
    light.traces.push_back(trace);
  }
  if (options.ambient_e_per_px > 0) light.screen_mask = visible_screen_mask(rig, options.mask);
  return light;
}

cv::Mat mean_electrons(const RenderedLight& light, const RenderOptions& options,
                       const SensorSettings& sensor, std::mt19937_64& rng) {
  cv::Mat electrons = light.flux_w * (sensor.exposure_s * sensor.gain_e_per_j);
  if (sensor.speckle_grain_px > 0) {
    electrons = electrons.mul(speckle_pattern(electrons.size(), sensor.speckle_grain_px, rng));
  }
  if (options.ambient_e_per_px > 0 && !light.screen_mask.empty()) {
    cv::Mat ambient;
    light.screen_mask.convertTo(ambient, CV_64F, options.ambient_e_per_px);
    // The same defocus softens the hole's rim and the mask's edges.
    if (options.blur_sigma_px > 0) {
      cv::GaussianBlur(ambient, ambient, cv::Size(0, 0), options.blur_sigma_px,
                       options.blur_sigma_px, cv::BORDER_REPLICATE);
    }
    electrons += ambient;
  }
  return electrons;
}

Photo photograph(RenderedLight light, const RenderOptions& options, const SensorSettings& sensor,
                 std::uint64_t seed) {
  validate_sensor(sensor);
  Photo photo;
  photo.light = std::move(light);
  std::mt19937_64 rng(seed);
  const cv::Mat electrons = mean_electrons(photo.light, options, sensor, rng);
  photo.image = electrons_to_image(electrons, sensor, rng);
  return photo;
}

Photo render_photo(const Rig& rig, const forward::TraceResult& result, const RenderOptions& options,
                   const SensorSettings& sensor, std::uint64_t seed) {
  validate_sensor(sensor);
  return photograph(render_light(rig, result, options), options, sensor, seed);
}

double exposure_for_peak(const RenderedLight& light, const SensorSettings& sensor,
                         double fraction) {
  double peak_w = 0;
  cv::minMaxLoc(light.flux_w, nullptr, &peak_w);
  if (!(peak_w > 0) || !(fraction > 0)) return sensor.exposure_s;
  return fraction * sensor.full_well_e / (peak_w * sensor.gain_e_per_j);
}

}  // namespace facetlab::render
