#pragma once

// One trace measured: by a flank fit when saturated, by windowed moments otherwise, with
// the fallbacks when either fails.

#include <vector>

#include "vision/detector_planes.h"
#include "vision/spot_moments.h"

namespace facetlab::vision::detail {

// The trace of one region (its pixels and summary) in `image`: a flank fit when saturated;
// a failed fit falls back to moments, and failed moments to the region's weighted
// centroid.
Trace measure_single(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                     const std::vector<cv::Point>& pixels, double margin_px);

}  // namespace facetlab::vision::detail
