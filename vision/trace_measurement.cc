#include "vision/trace_measurement.h"

#include <algorithm>
#include <cmath>

#include "vision/gaussian_fit.h"

namespace facetlab::vision::detail {

Trace measure_single(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                     const std::vector<cv::Point>& pixels, double margin_px) {
  Trace t;
  t.u = summary.centroid_u;
  t.v = summary.centroid_v;
  t.area_px = static_cast<int>(pixels.size());
  t.saturated_px = summary.saturated_px;
  t.saturated = summary.saturated_px > 0;
  t.peak_snr = summary.peak / noise_of(planes, summary.peak_pixel.x, summary.peak_pixel.y);
  if (t.saturated && fit_saturated(planes, image, summary, pixels, &t)) return t;
  Trace trial = t;
  if (windowed_moments(planes, image, moments_radius(summary, margin_px, t.saturated), &trial)) {
    return trial;
  }
  double f = 0;
  for (const auto& p : pixels) f += std::max(0.0f, planes.residual->at<float>(p));
  t.flux = f;
  t.sigma_u_px = t.sigma_v_px = summary.size_sigma_px / std::sqrt(std::max(1.0, t.peak_snr));
  return t;
}

}  // namespace facetlab::vision::detail
