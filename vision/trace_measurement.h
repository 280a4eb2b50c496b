#pragma once

// One trace measured: by windowed moments (clipped pixels included when saturated), with
// plausibility checks and fallbacks.

#include <vector>

#include "vision/detector_planes.h"
#include "vision/spot_moments.h"

namespace facetlab::vision::detail {

// The trace of one region (its pixels and summary) in `image`. Saturated: moments with the
// clipped pixels, else the flank fit; then moments of the unclipped pixels; each result
// must be plausible, and the last fallback is the region's weighted centroid.
// A measurement to keep: finite, its centre within the region's extent (+1 px) of the
// region's centroid, its sigmas no larger than that extent, its size at most twice it.
bool plausible(const Trace& trace, const RegionSummary& summary);

Trace measure_single(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                     const std::vector<cv::Point>& pixels, double margin_px);

// The cheap last resort: the region's positive-value centroid and flux, sigma its size
// over the square root of its peak SNR.
Trace region_trace(const Planes& planes, const RegionSummary& summary,
                   const std::vector<cv::Point>& pixels);

}  // namespace facetlab::vision::detail
