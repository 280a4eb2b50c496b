#pragma once

// The report's SVG drawings: the per-photo overlay of the traces, the scatter of the
// residuals and the histogram of their magnitudes (tools/report_html.h says what each shows).

#include <string>
#include <vector>

#include "inverse/reconstruct.h"

namespace facetlab::inverse::report {

// The extent an overlay shows: the image, or, when its size is not known, the traces.
struct Extent {
  double left = -0.5, top = -0.5, width = 100.0, height = 100.0;
};

Extent overlay_extent(const ReconstructResult& result, int photo_index);

// The residuals whose detected and predicted pixels are both finite: the drawable ones.
std::vector<const TraceResidual*> finite_residuals(const ReconstructResult& result);

// Root mean square of |detected - predicted| over the drawable residuals; 0 when there are none.
double residual_rms_px(const ReconstructResult& result);

// <svg class="overlay">: one photo's detected, CAD and fitted traces, with each matched
// residual drawn `magnification` times longer.
std::string overlay_svg(const ReconstructResult& result, int photo_index, const Extent& extent,
                        double magnification);

// <svg class="scatter">: detected - fitted, du against dv in px, with the RMS circle.
std::string scatter_svg(const ReconstructResult& result);

// <svg class="histogram">: the residual magnitudes, with the RMS marked.
std::string histogram_svg(const ReconstructResult& result);

}  // namespace facetlab::inverse::report
