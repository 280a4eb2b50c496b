#pragma once

// A trace measured by its moments: the summary of a region's pixels (peak, centroid, size
// scales), the window a trace's light may be looked for in, and the intensity-weighted
// first and second moments in a soft-edged circular window re-centred to its fixed point.

#include <opencv2/core.hpp>
#include <vector>

#include "vision/detector_planes.h"

namespace facetlab::vision::detail {

struct RegionSummary {
  cv::Point peak_pixel;
  double peak = 0;
  double centroid_u = 0, centroid_v = 0;  // weighted by the positive values
  double size_sigma_px = 1;               // from the half-maximum area
  double fifth_max_extent_px = 0;  // farthest pixel above a fifth of the peak from the centroid
  double extent_px = 0;            // farthest pixel from the centroid
  int saturated_px = 0;
};

RegionSummary summarise(const Planes& planes, const std::vector<cv::Point>& pixels);

// The component's pixels grown by margin_px (a disc), without other components' pixels
// and clipped to the image: where a trace's light below the grow threshold still is.
// Returns the patch rectangle and the window over it.
cv::Rect grown_window(const Planes& planes, const Component& own, int margin_px, cv::Mat* window);

// Centre, flux, second moments and their sigmas from the first moments in a circular
// window of `radius` px re-centred until it stops moving, starting at (trace->u,
// trace->v). False (and *trace untouched) when the window holds no light or runs off.
// keep_clipped: saturated pixels and their neighbours count at their (clipped) values,
// which for a trace of uniform irradiance (a polygon's flat top, thesis ch. 8.1) keeps
// the centroid where the light is; otherwise they are left out.
bool windowed_moments(const Planes& planes, const TraceImage& image, double radius, Trace* trace,
                      bool keep_clipped = false);

// Radius of the moment window for a trace of this summary: large enough for all its light.
double moments_radius(const RegionSummary& summary, double margin_px, bool saturated);

}  // namespace facetlab::vision::detail
