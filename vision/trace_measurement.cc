#include "vision/trace_measurement.h"

#include <algorithm>
#include <cmath>

#include "vision/gaussian_fit.h"

namespace facetlab::vision::detail {

bool plausible(const Trace& t, const RegionSummary& summary) {
  const double moved = std::hypot(t.u - summary.centroid_u, t.v - summary.centroid_v);
  const double size2 = 0.5 * (t.m_uu + t.m_vv);
  return std::isfinite(t.u) && std::isfinite(t.v) && std::isfinite(t.sigma_u_px) &&
         std::isfinite(t.sigma_v_px) && moved <= summary.extent_px + 1.0 &&
         t.sigma_u_px <= summary.extent_px + 1.0 && t.sigma_v_px <= summary.extent_px + 1.0 &&
         std::isfinite(size2) && size2 >= 0 && std::sqrt(size2) <= 2.0 * summary.extent_px + 3.0;
}

Trace measure_single(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                     const std::vector<cv::Point>& pixels, double margin_px) {
  // The last resort first: every estimate below starts from it and falls back to it.
  const Trace t = region_trace(planes, summary, pixels);
  const double radius = moments_radius(summary, margin_px, t.saturated);
  if (t.saturated) {
    // A saturated trace is mostly a clipped flat top with hard, blurred edges: its
    // moments, clipped pixels included, sit where its light is. The Gaussian flank fit
    // is the fallback, kept only when its result is plausible.
    // The clipped pixels hide the flux: the fit's model fills them in where it is
    // plausible, else the clipped sum stands (a lower bound).
    Trace fitted = t;
    const bool fit_ok =
        fit_saturated(planes, image, summary, pixels, &fitted) && plausible(fitted, summary);
    Trace trial = t;
    if (windowed_moments(planes, image, radius, &trial, true) && plausible(trial, summary)) {
      trial.method = CentroidMethod::kSaturatedMoments;
      if (fit_ok && fitted.flux > trial.flux) {
        trial.flux = fitted.flux;
        trial.flux_sigma = fitted.flux_sigma;
        trial.peak_snr = fitted.peak_snr;
      }
      return trial;
    }
    if (fit_ok) return fitted;
  }
  Trace trial = t;
  if (windowed_moments(planes, image, radius, &trial) && plausible(trial, summary)) return trial;
  return t;
}

Trace region_trace(const Planes& planes, const RegionSummary& summary,
                   const std::vector<cv::Point>& pixels) {
  Trace t;
  t.u = summary.centroid_u;
  t.v = summary.centroid_v;
  t.area_px = static_cast<int>(pixels.size());
  t.saturated_px = summary.saturated_px;
  t.saturated = summary.saturated_px > 0;
  t.peak_snr = summary.peak / noise_of(planes, summary.peak_pixel.x, summary.peak_pixel.y);
  double f = 0;
  for (const auto& p : pixels) f += std::max(0.0f, planes.residual->at<float>(p));
  t.flux = f;
  t.sigma_u_px = t.sigma_v_px = summary.size_sigma_px / std::sqrt(std::max(1.0, t.peak_snr));
  return t;
}

}  // namespace facetlab::vision::detail
