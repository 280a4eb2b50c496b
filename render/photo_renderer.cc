#include "render/photo_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "forward/screen_geometry.h"
#include "render/energy_buffer.h"
#include "render/trace_cells.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::render {

using forward::in_screen_hole;
using forward::screen_hole_center_in_rig;
using rig::Camera;
using rig::pixel_from_screen_point;
using rig::pixel_in_image;
using rig::Rig;
using rig::screen_point_from_pixel;

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Below this blur the cells are integrated over the pixels' areas exactly (sharp focus:
// the pixel's box is the only smoothing) and blurred by the discrete Gaussian; from it on
// the bilinear splat's one-pixel tent (variance 1/6 px^2) is small beside the blur's own.
constexpr double kAreaIntegrationBelowPx = 1.0;

bool area_integration(const RenderOptions& options) {
  return options.blur_sigma_px < kAreaIntegrationBelowPx;
}

struct TraceAccumulator {
  RenderedTrace* trace;
  cv::Mat* flux_w;
  const cv::Mat* mask;
};

void render_trace(const Rig& rig, const Projector& projector,
                  const std::optional<Eigen::AlignedBox2d>& view, const forward::ExitBeam& beam,
                  const RenderOptions& options, const ExitBeamProfile& profile,
                  const std::vector<double>& kernel, const TraceAccumulator& out) {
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
  const bool by_area = area_integration(options);
  Vector2d moment_error = Vector2d::Zero();  // the pixel grid's shift of the first moment
  // A beam profile weights each cell by the input irradiance its light left from; the
  // trace's flux becomes the weighted sum (culled and unprojectable parts count unweighted).
  double weighted_flux_w = subdivision.outside_w;
  for (const CellGrid& grid : grids) {
    for_each_cell(grid, [&](const ImagedPoint& a, const ImagedPoint& b, const ImagedPoint& c) {
      double e = grid.energy_per_cell_w;
      if (!a.projected() || !b.projected() || !c.projected()) {
        weighted_flux_w += e;
        return;  // stays "outside"
      }
      const Vector3d screen_centroid = (a.screen + b.screen + c.screen) / 3.0;
      e *= profile.weight_at(screen_centroid);
      weighted_flux_w += e;
      if (in_screen_hole(rig.screen, screen_centroid)) {
        trace.hole_w += e;
        return;
      }
      if (buffer.width > 0 && buffer.height > 0) {
        if (by_area) {
          area_splat(a.pixel, b.pixel, c.pixel, e, &buffer, &moment_error);
        } else {
          splat((a.pixel + b.pixel + c.pixel) / 3.0, e, &buffer);
        }
      }
    });
  }
  if (!profile.flat) trace.flux_w = weighted_flux_w;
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
      trace.peak_w = std::max(trace.peak_w, e);
      sum_u += e * u;
      sum_v += e * v;
    }
  }
  // Everything not in the image, the hole or the mask left the image (or its cells could
  // not be projected): the balance closes by construction, and the tests check the image
  // part independently.
  trace.outside_w = trace.flux_w - trace.image_w - trace.hole_w - trace.masked_w;
  // The truth is the energy centroid of the light itself: area integration moves the
  // pixels' first moment by moment_error (pixel locking), which the bilinear splat never does.
  if (trace.image_w > 0) {
    trace.pixel = (Vector2d(sum_u, sum_v) + moment_error) / trace.image_w;
  }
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
      const double angle = 2 * kPi * k / 64;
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
  const std::vector<double> kernel = area_integration(options)
                                         ? discrete_gaussian_kernel(options.blur_sigma_px)
                                         : gaussian_kernel(options.blur_sigma_px);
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
      const ExitBeamProfile flat;
      const ExitBeamProfile& profile =
          index < options.beam_profiles.size() ? options.beam_profiles[index] : flat;
      render_trace(rig, projector, view, beam, options, profile, kernel,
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

double exposure_for_saturated_fraction(const RenderedLight& light, const SensorSettings& sensor,
                                       double fraction) {
  std::vector<double> peaks_w;
  for (const RenderedTrace& trace : light.traces) {
    if (trace.visible && trace.peak_w > 0) peaks_w.push_back(trace.peak_w);
  }
  if (peaks_w.empty() || !(fraction > 0)) return sensor.exposure_s;
  std::sort(peaks_w.begin(), peaks_w.end(), std::greater<>());
  const auto wanted = static_cast<size_t>(std::ceil(std::min(1.0, fraction) * peaks_w.size()));
  const double faintest_saturated_w = peaks_w[std::max<size_t>(1, wanted) - 1];
  // A hair above: the faintest of them must clip, not land exactly on the well.
  return 1.000001 * sensor.full_well_e / (faintest_saturated_w * sensor.gain_e_per_j);
}

}  // namespace facetlab::render