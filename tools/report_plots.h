#pragma once

// The report's SVG drawings: the per-photo overlay of the traces, the scatter of the
// residuals and the histogram of their magnitudes (tools/report_html.h says what each shows).

#include <optional>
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

// What an overlay draws besides the traces.
struct OverlayLayers {
  // The photo behind the traces, an image URI (data:image/...;base64,...) covering the
  // whole image; empty for none.
  std::string background_uri;
  // With a background: the photo's element id in the page; an overlay with
  // background_by_reference draws it with <use> instead of a second copy of the image.
  std::string background_id;
  bool background_by_reference = false;
  // A region another figure shows zoomed in, outlined; none when width <= 0.
  Extent zoom_marker{0.0, 0.0, 0.0, 0.0};
  // Ticks with pixel coordinates (u right, v down) along the top and left edges.
  bool axes = true;
  std::string css_class = "overlay";
  // Marker size in image pixels per 1/200 of the view; 0: the view's larger side / 200.
  double marker_unit_px = 0.0;
};

// <svg class="overlay">: one photo's detected, CAD and fitted traces, with each matched
// residual drawn `magnification` times longer, over the layers asked for.
std::string overlay_svg(const ReconstructResult& result, int photo_index, const Extent& extent,
                        double magnification, const OverlayLayers& layers = {});

// The square of a fifth of the extent's larger side holding the most markers of the photo
// (detected, CAD and fitted traces), when it holds at least 6 and at least 3 times as many as
// the same area would on average: the crowded part a zoomed inset shows. Nothing otherwise.
std::optional<Extent> crowded_window(const ReconstructResult& result, int photo_index,
                                     const Extent& extent);

// <figure> with the crowded window of the photo's overlay (class "overlay-zoom") at its own
// scale, and a caption naming the window and its magnification.
std::string zoom_figure_html(const ReconstructResult& result, int photo_index, const Extent& window,
                             const OverlayLayers& layers);

// <svg class="scatter">: detected - fitted, du against dv in px, with the RMS circle.
std::string scatter_svg(const ReconstructResult& result);

// <svg class="histogram">: the residual magnitudes, with the RMS marked.
std::string histogram_svg(const ReconstructResult& result);

}  // namespace facetlab::inverse::report
