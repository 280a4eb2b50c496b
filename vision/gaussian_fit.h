#pragma once

// Traces measured by fitting Gaussians where moments cannot work: a saturated trace's
// unsaturated flank (an elliptical Gaussian), and touching traces that overlap much
// (circular Gaussians fitted jointly). Weighted least squares, weights 1 / pixel variance.

#include <opencv2/core.hpp>
#include <vector>

#include "vision/detector_planes.h"
#include "vision/spot_moments.h"

namespace facetlab::vision::detail {

// A saturated trace: an elliptical Gaussian fitted to the usable pixels of its window near
// the saturated plateau; the flux takes the model where the pixels clipped. False (and
// *trace untouched) when the trace has no saturated pixel or the fit fails.
bool fit_saturated(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                   const std::vector<cv::Point>& pixels, Trace* trace);

// Touching traces (one region and summary each, of the component `own`): circular
// Gaussians fitted jointly over the component's box and a margin; each trace's flux is the
// data shared out in proportion to the fitted models. Appends one trace per region to
// *traces; false (nothing appended) for too many regions or a failed fit.
bool fit_blend(const Planes& planes, const Component& own,
               const std::vector<RegionSummary>& summaries,
               const std::vector<std::vector<cv::Point>>& regions, cv::Rect component_box,
               std::vector<Trace>* traces);

}  // namespace facetlab::vision::detail
