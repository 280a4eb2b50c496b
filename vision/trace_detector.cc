#include "vision/trace_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "vision/component_split.h"
#include "vision/deblend.h"
#include "vision/detector_planes.h"
#include "vision/gaussian_fit.h"
#include "vision/segmentation.h"
#include "vision/spot_moments.h"
#include "vision/trace_measurement.h"

namespace facetlab::vision {
namespace {

using detail::Component;
using detail::Planes;
using detail::RegionSummary;
using detail::TraceImage;

double estimate_gain(const Background& background, const DetectOptions& options) {
  if (options.gain_e_per_dn > 0) return options.gain_e_per_dn;
  // A photon-limited background of level L (DN above black) has variance L / gain; read
  // noise only adds variance, so this errs toward more photon noise (larger sigmas).
  const double above_black = background.median_level - options.black_level_dn;
  const double variance = background.median_noise * background.median_noise;
  if (!(above_black > 0) || !(variance > 0)) return 1.0;
  return std::clamp(above_black / variance, 1e-3, 1e6);
}

// The rounding to whole codes, added to each cell's measured noise: where the noise is
// below a code step (an 8-bit photo of a dim screen) the background reads one or two codes
// and patches of the higher one would otherwise stand many "sigmas" above the level.
void add_quantisation_noise(const LinearImage& image, Background* background) {
  for (int r = 0; r < background->noise_grid.rows; ++r) {
    for (int c = 0; c < background->noise_grid.cols; ++c) {
      float& noise = background->noise_grid.at<float>(r, c);
      const double q = quantisation_variance(image, background->level_grid.at<float>(r, c));
      noise = static_cast<float>(std::sqrt(noise * noise + q));
    }
  }
  background->median_noise = grid_median(background->noise_grid);
}

// The second background pass: the residual with everything above 3 sigma (and the flagged
// pixels) masked, which also removes the traces' faint halos. `residual` is corrected in
// place; the returned background's grid is the sum of both passes' grids (the
// interpolation is linear in the grid).
Background refine_background(const LinearImage& image, const cv::Mat& flags,
                             const Background& first, const DetectOptions& options,
                             cv::Mat& residual) {
  cv::Mat bright = cv::Mat::zeros(image.values.size(), CV_8U);
  detail::threshold_filtered(residual, first, image.saturated, options.smoothing_sigma_px, 3.0, 3.0,
                             255, 255, bright, nullptr);
  cv::dilate(bright, bright, cv::Mat::ones(7, 7, CV_8U));
  bright |= flags;
  Background correction = estimate_background(residual, bright, options.background);
  detail::subtract_background(residual, correction, residual);
  correction.level_grid += first.level_grid;
  correction.median_level = grid_median(correction.level_grid);
  // Its noise replaces the first pass's, so it carries the rounding to codes as well.
  add_quantisation_noise(image, &correction);
  return correction;
}

// The traces of one connected component, appended to *traces. Several regions that
// overlap little (rendered polygons whose blurred wings touch) are shared out by symmetric
// templates, which assume no shape; regions that overlap much (the saddle high on both)
// are fitted as Gaussians, which the templates cannot separate.
void measure_component(const Planes& planes, const Component& component,
                       const DetectOptions& options, std::vector<Trace>* traces) {
  std::vector<double> saddle_fraction;
  // A huge component (a merged field of plateaus) is measured whole: bounded work.
  const auto regions = static_cast<int>(component.pixels.size()) > options.max_split_pixels
                           ? std::vector<std::vector<cv::Point>>{component.pixels}
                           : detail::split_component(planes, component.pixels, component.box,
                                                     options, &saddle_fraction);
  std::vector<RegionSummary> summaries;
  for (const auto& region : regions) summaries.push_back(detail::summarise(planes, region));
  const double margin = options.window_margin_px;
  // More touching traces than the templates can share out in bounded work (each round
  // costs traces x patch pixels): each region is taken as it is.
  constexpr std::size_t kMaxTemplateTraces = 64;
  if (regions.size() > kMaxTemplateTraces) {
    for (std::size_t k = 0; k < regions.size(); ++k) {
      traces->push_back(detail::region_trace(planes, summaries[k], regions[k]));
      traces->back().blended = true;
    }
    return;
  }
  if (regions.size() > 1) {
    const double overlap = *std::max_element(saddle_fraction.begin(), saddle_fraction.end());
    if (overlap > options.blend_fit_saddle_fraction &&
        detail::fit_blend(planes, component, summaries, regions, component.box, traces)) {
      return;
    }
    for (const Trace& t : detail::deblend(planes, component, regions, summaries, margin)) {
      traces->push_back(t);
    }
    return;
  }
  // The window reaches the moment circle (which may go beyond the component's pixels).
  const RegionSummary& summary = summaries[0];
  const double reach =
      detail::moments_radius(summary, margin, summary.saturated_px > 0) - summary.extent_px;
  TraceImage alone;
  const cv::Rect patch = detail::grown_window(
      planes, component, static_cast<int>(std::ceil(std::max(margin, reach))) + 1, &alone.window);
  alone.values = (*planes.residual)(patch);
  alone.origin = patch.tl();
  traces->push_back(detail::measure_single(planes, alone, summary, regions[0], margin));
}

// The saturated fraction of the pixels not ignored (the flags say kIgnored for every
// pixel the caller's mask and hole do).
double saturated_fraction(const cv::Mat& saturated, const cv::Mat& flags) {
  long considered = 0, saturated_considered = 0;
  for (int y = 0; y < flags.rows; ++y) {
    const uchar* sat = saturated.ptr<uchar>(y);
    const uchar* f = flags.ptr<uchar>(y);
    for (int x = 0; x < flags.cols; ++x) {
      const bool ignored = (f[x] & detail::kIgnored) != 0;
      considered += ignored ? 0 : 1;
      saturated_considered += (sat[x] && !ignored) ? 1 : 0;
    }
  }
  return considered > 0
             ? static_cast<double>(saturated_considered) / static_cast<double>(considered)
             : 0;
}

// The fraction of the pixels not ignored that carry `bit`.
double flagged_fraction(const cv::Mat& flags, uchar bit) {
  long considered = 0, flagged = 0;
  for (int y = 0; y < flags.rows; ++y) {
    const uchar* f = flags.ptr<uchar>(y);
    for (int x = 0; x < flags.cols; ++x) {
      if (f[x] & detail::kIgnored) continue;
      ++considered;
      flagged += (f[x] & bit) ? 1 : 0;
    }
  }
  return considered > 0 ? static_cast<double>(flagged) / static_cast<double>(considered) : 0;
}

std::string percent_text(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0f%%", 100 * fraction);
  return text;
}

// The detection proper; `residual` is the buffer the residual is written to, which may be
// image.values itself (detect_traces(LinearImage&&)).
DetectionResult detect(const LinearImage& image, cv::Mat residual, const DetectOptions& options) {
  const cv::Mat& values = image.values;
  DetectionResult result;
  result.saturation_level = image.saturation_level;
  result.saturated = image.saturated;
  result.ignored = detail::ignored_pixels(values.size(), options);
  result.mask = options.mask;
  result.hole = options.hole;
  // At or next to saturation, or ignored: neither background nor centre may use these.
  cv::Mat flags = detail::initial_flags(image.saturated, result.ignored);

  result.saturated_fraction = saturated_fraction(image.saturated, flags);
  if (result.saturated_fraction > options.max_saturated_fraction) {
    result.refusal = "over-exposed: " + percent_text(result.saturated_fraction) +
                     " of the pixels are saturated (shorten the exposure)";
    return result;
  }

  // One background pass: sigma clipping drops the trace pixels of a cell, and a cell a
  // trace dominates is replaced by its neighbours' median; optionally a second pass.
  result.background = estimate_background(values, flags, options.background);
  add_quantisation_noise(image, &result.background);
  detail::subtract_background(values, result.background, residual);
  if (options.refine_background) {
    result.background = refine_background(image, flags, result.background, options, residual);
  }
  result.gain_e_per_dn = estimate_gain(result.background, options);

  std::vector<cv::Point> seeds;
  detail::threshold_filtered(residual, result.background, image.saturated,
                             options.smoothing_sigma_px, options.min_snr, options.grow_snr,
                             detail::kSeed, detail::kGrow, flags, &seeds);
  const double signal_fraction = flagged_fraction(flags, detail::kGrow);
  if (signal_fraction > options.max_signal_fraction) {
    result.refusal = percent_text(signal_fraction) +
                     " of the pixels stand above the noise: the background and noise model "
                     "does not describe this photo (noise clipped at black? set a black "
                     "level above the read noise)";
    result.traces.clear();
    result.residual = residual;
    result.components = flags;
    return result;
  }
  const std::vector<Component> components = detail::grow_components(seeds, flags);

  Planes planes;
  planes.residual = &residual;
  planes.background = &result.background;
  planes.flags = &flags;
  planes.saturated = &image.saturated;
  planes.gain = result.gain_e_per_dn;
  for (const Component& component : components) {
    if (static_cast<int>(component.pixels.size()) < options.min_area_px) continue;
    measure_component(planes, component, options, &result.traces);
  }
  for (auto& t : result.traces) {
    t.sigma_px = std::sqrt(0.5 * (t.sigma_u_px * t.sigma_u_px + t.sigma_v_px * t.sigma_v_px));
    t.size_sigma_px = std::sqrt(std::max(0.0, 0.5 * (t.m_uu + t.m_vv)));
  }
  std::sort(result.traces.begin(), result.traces.end(),
            [](const Trace& a, const Trace& b) { return a.flux > b.flux; });
  for (std::size_t i = 0; i < result.traces.size(); ++i) result.traces[i].id = static_cast<int>(i);

  result.residual = residual;
  result.components = flags;
  return result;
}

}  // namespace

DetectionResult detect_traces(const LinearImage& image, const DetectOptions& options) {
  return detect(image, cv::Mat(image.values.size(), CV_32F), options);
}

DetectionResult detect_traces(LinearImage&& image, const DetectOptions& options) {
  const LinearImage consumed = std::move(image);
  return detect(consumed, consumed.values, options);
}

}  // namespace facetlab::vision
