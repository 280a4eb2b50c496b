#include "vision/spot_moments.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "util/math.h"

namespace facetlab::vision::detail {
namespace {

constexpr double kTwoLn2 = 1.3862943611198906;  // 2 ln 2: a Gaussian's half-maximum area / (pi s^2)

// A saturated pixel with a 4-neighbour that is not (or the image border).
bool plateau_outline(const Planes& planes, int x, int y) {
  const cv::Mat& saturated = *planes.saturated;
  const int dx[4] = {1, -1, 0, 0};
  const int dy[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int nx = x + dx[k], ny = y + dy[k];
    if (nx < 0 || ny < 0 || nx >= saturated.cols || ny >= saturated.rows) return true;
    if (!saturated.at<uchar>(ny, nx)) return true;
  }
  return false;
}

}  // namespace

RegionSummary summarise(const Planes& planes, const std::vector<cv::Point>& pixels) {
  RegionSummary s;
  s.peak = -1e300;
  double sw = 0, su = 0, sv = 0;
  for (const auto& p : pixels) {
    const double r = planes.residual->at<float>(p);
    if (r > s.peak) {
      s.peak = r;
      s.peak_pixel = p;
    }
    if (planes.saturated->at<uchar>(p)) ++s.saturated_px;
    if (r > 0) {
      sw += r;
      su += r * p.x;
      sv += r * p.y;
    }
  }
  s.centroid_u = sw > 0 ? su / sw : s.peak_pixel.x;
  s.centroid_v = sw > 0 ? sv / sw : s.peak_pixel.y;
  int half = 0;
  // A fifth of the peak, but well above the noise (at peak SNR 10 a fifth is 2 sigma and
  // noise pixels far out would widen the window for nothing).
  const double fifth =
      std::max(0.2 * s.peak, 5.0 * noise_of(planes, s.peak_pixel.x, s.peak_pixel.y));
  for (const auto& p : pixels) {
    const double d = length(p.x - s.centroid_u, p.y - s.centroid_v);
    s.extent_px = std::max(s.extent_px, d);
    const double r = planes.residual->at<float>(p);
    if (r > 0.5 * s.peak) ++half;
    if (r > fifth) s.fifth_max_extent_px = std::max(s.fifth_max_extent_px, d);
  }
  s.size_sigma_px = std::sqrt(std::max(1, half) / (kPi * kTwoLn2));
  return s;
}

// The component's pixels grown by margin_px (a disc), without other components' pixels
// and clipped to the image: where a trace's light below the grow threshold still is.
// Returns the patch rectangle and the window over it.
cv::Rect grown_window(const Planes& planes, const Component& own, int margin_px, cv::Mat* window) {
  const cv::Rect image(cv::Point(0, 0), planes.flags->size());
  const cv::Rect patch =
      (own.box + cv::Size(2 * margin_px, 2 * margin_px) - cv::Point(margin_px, margin_px)) & image;
  cv::Mat padded =
      cv::Mat::zeros(own.box.height + 2 * margin_px, own.box.width + 2 * margin_px, CV_8U);
  own.own.copyTo(padded(cv::Rect(margin_px, margin_px, own.box.width, own.box.height)));
  if (margin_px > 0) {
    cv::dilate(padded, padded,
               cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                         cv::Size(2 * margin_px + 1, 2 * margin_px + 1)));
  }
  const cv::Point offset = patch.tl() - (own.box.tl() - cv::Point(margin_px, margin_px));
  *window = padded(cv::Rect(offset, patch.size())).clone();
  for (int y = 0; y < patch.height; ++y) {
    uchar* w = window->ptr<uchar>(y);
    for (int x = 0; x < patch.width; ++x) {
      if (w[x] && other_component(planes, own, patch.x + x, patch.y + y)) w[x] = 0;
    }
  }
  return patch;
}

// First moments in a circular window of the given radius with a one-pixel soft edge
// (weight = the part of the pixel inside, approximately), re-centred on the result until
// it moves less than 1e-5 px. For a symmetric trace the fixed point is its centre
// whatever the window cuts off, and for any shape it is the energy centroid once the
// window holds all of the light (the radius rule in moments_radius), so no bias; the
// window only limits the noise. Unusable pixels (saturated, ignored) and pixels outside
// the trace image's window are left out.
bool windowed_moments(const Planes& planes, const TraceImage& image, double radius, Trace* trace,
                      bool keep_clipped) {
  const uchar unusable = keep_clipped ? kIgnored : kUnusable;
  const cv::Rect bounds(image.origin, image.values.size());
  auto box_of = [&](double u, double v) {
    const int x0 = static_cast<int>(std::floor(u - radius - 1));
    const int y0 = static_cast<int>(std::floor(v - radius - 1));
    const int x1 = static_cast<int>(std::ceil(u + radius + 1));
    const int y1 = static_cast<int>(std::ceil(v + radius + 1));
    return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & bounds;
  };
  auto weight = [&](int x, int y, double u, double v) {
    const double a = std::clamp(radius + 0.5 - length(x - u, y - v), 0.0, 1.0);
    if (a <= 0 || !image.in_window(x, y) || (planes.flags->at<uchar>(y, x) & unusable)) return 0.0;
    return a;
  };
  double u = trace->u, v = trace->v;
  for (int iteration = 0; iteration < 40; ++iteration) {
    const cv::Rect box = box_of(u, v);
    double f = 0, fu = 0, fv = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
      for (int x = box.x; x < box.x + box.width; ++x) {
        const double a = weight(x, y, u, v);
        if (a <= 0) continue;
        const double r = image.value(x, y);
        f += a * r;
        fu += a * r * x;
        fv += a * r * y;
      }
    }
    if (!(f > 0)) return false;
    const double nu = fu / f, nv = fv / f;
    const double step = length(nu - u, nv - v);
    u = nu;
    v = nv;
    if (length(u - trace->u, v - trace->v) > radius) return false;  // ran off
    if (step < 1e-5) break;
  }
  // Final sums at the converged centre: flux, second moments, and the propagated variance
  // var(u) = sum a^2 var_i (x_i - u)^2 / F^2.
  const cv::Rect box = box_of(u, v);
  double f = 0, var_f = 0, var_u = 0, var_v = 0, muu = 0, mvv = 0, muv = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const double a = weight(x, y, u, v);
      if (a <= 0) continue;
      const double r = image.value(x, y);
      // A clipped pixel reads the top code whatever the light: no noise, but on the
      // plateau's outline it stands for a pixel the trace may cover only in part
      // (clipped at any coverage above saturation / its true level): its weight is
      // uncertain by a uniform share of its value, variance value^2 / 12.
      const double var = planes.saturated->at<uchar>(y, x)
                             ? (plateau_outline(planes, x, y) ? r * r / 12.0 : 0.0)
                             : image.variance(planes, x, y);
      const double du = x - u, dv = y - v;
      f += a * r;
      var_f += a * a * var;
      var_u += a * a * var * du * du;
      var_v += a * a * var * dv * dv;
      muu += a * r * du * du;
      mvv += a * r * dv * dv;
      muv += a * r * du * dv;
    }
  }
  if (!(f > 0)) return false;
  trace->u = u;
  trace->v = v;
  trace->flux = f;
  trace->flux_sigma = std::sqrt(var_f);
  trace->sigma_u_px = std::sqrt(var_u) / f;
  trace->sigma_v_px = std::sqrt(var_v) / f;
  trace->m_uu = muu / f;
  trace->m_vv = mvv / f;
  trace->m_uv = muv / f;
  trace->method = CentroidMethod::kMoments;
  return true;
}

// Radius of the moment window: 2.5 size sigmas (95 % of a Gaussian's flux; the noise
// grows as the window's area) but at least the farthest pixel above a fifth of the peak
// plus a margin for the blurred edge (a Gaussian of 1.5 px leaves 0.3 % of an edge's
// light beyond 1.3 px + 2 px), so that an extended or lopsided polygonal trace (thesis ch. 8.1)
// lies wholly inside and the window's fixed point is its energy centroid, not the centre
// of its brightest part. For a Gaussian spot both give ~2.5 sigma. A saturated trace
// measured by moments (failed flank fit) needs its whole extent.
double moments_radius(const RegionSummary& summary, double margin_px, bool saturated) {
  double radius = std::max(2.5, 2.5 * summary.size_sigma_px + 1.0);
  radius = std::max(radius, summary.fifth_max_extent_px + margin_px);
  if (saturated) radius = std::max(radius, summary.extent_px + 1.0);
  return radius;
}

}  // namespace facetlab::vision::detail
