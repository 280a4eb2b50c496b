#pragma once

// Touching traces in one connected component split apart: a flooding watershed from the
// brightest pixel down on a lightly smoothed copy of the residual, where a second maximum
// becomes its own trace only if the dip to the saddle is significant.

#include <opencv2/core.hpp>
#include <vector>

#include "vision/detector_planes.h"

namespace facetlab::vision::detail {

// The component's pixels (inside `box`), split into traces. *saddle_fraction gets, per
// trace, its highest saddle with another trace over its peak (0 when alone): how much the
// traces overlap.
std::vector<std::vector<cv::Point>> split_component(const Planes& planes,
                                                    const std::vector<cv::Point>& pixels,
                                                    cv::Rect box, const DetectOptions& options,
                                                    std::vector<double>* saddle_fraction);

}  // namespace facetlab::vision::detail
