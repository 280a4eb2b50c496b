#pragma once

// An overlay a person can check at a glance: the photo tone-mapped with an asinh stretch
// (the traces span 10^4 and more; a linear map shows only the brightest), a circle of
// 3 size sigmas round each trace with its id, arrows along the protrusions, saturated
// traces in another colour, the laser hole's circle and the mask's outline (what was
// ignored), and a legend in a band below the photo, where it cannot hide a trace.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vision/protrusions.h"

namespace facetlab::vision {

// 8-bit BGR image: the photo's pixels at their own coordinates (the top image.rows rows of
// the photo's height), then the legend band.
cv::Mat draw_overlay(const DetectionResult& result,
                     const std::vector<std::vector<Protrusion>>& protrusions);

// PNG bytes of the overlay (for write_file_atomically).
std::string overlay_png(const DetectionResult& result,
                        const std::vector<std::vector<Protrusion>>& protrusions);

}  // namespace facetlab::vision
