#pragma once

// Touching traces that overlap little shared out by symmetric templates (the SDSS
// deblender's idea), each share measured like a trace alone.

#include <opencv2/core.hpp>
#include <vector>

#include "vision/detector_planes.h"
#include "vision/spot_moments.h"

namespace facetlab::vision::detail {

// A trace's template about `centre` (patch coordinates) in `light`: the light symmetric
// about the centre, falling monotonically outward; zero outside `window`.
cv::Mat symmetric_template(const cv::Mat& light, const cv::Mat& window, cv::Point2d centre);

// The traces of a component's regions (one summary each), measured from their shares of
// the light.
std::vector<Trace> deblend(const Planes& planes, const Component& own,
                           const std::vector<std::vector<cv::Point>>& regions,
                           const std::vector<RegionSummary>& summaries, double margin_px);

}  // namespace facetlab::vision::detail
