#include "vision/trace_measurement.h"

#include <algorithm>
#include <cmath>
#include <optional>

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
  // The windowed moments from t, when they succeed and are plausible.
  auto moments = [&](bool keep_clipped) -> std::optional<Trace> {
    Trace trial = t;
    if (!windowed_moments(planes, image, radius, &trial, keep_clipped) ||
        !plausible(trial, summary)) {
      return std::nullopt;
    }
    return trial;
  };
  if (t.saturated) {
    // A saturated trace is mostly a clipped flat top with hard, blurred edges: its
    // moments, clipped pixels included, sit where its light is. The Gaussian flank fit
    // is the fallback, kept only when its result is plausible.
    // The clipped pixels hide the flux: the fit's model fills them in where it is
    // plausible, else the clipped sum stands (a lower bound).
    std::optional<Trace> fitted = t;
    if (!fit_saturated(planes, image, summary, pixels, &*fitted) || !plausible(*fitted, summary)) {
      fitted.reset();
    }
    if (std::optional<Trace> clipped = moments(true)) {
      clipped->method = CentroidMethod::kSaturatedMoments;
      if (fitted && fitted->flux > clipped->flux) {
        clipped->flux = fitted->flux;
        clipped->flux_sigma = fitted->flux_sigma;
        clipped->peak_snr = fitted->peak_snr;
      }
      return *clipped;
    }
    if (fitted) return *fitted;
  }
  return moments(false).value_or(t);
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
