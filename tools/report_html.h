#pragma once

// What `facetlab reconstruct` shows a person in a browser: a one-file HTML report (--report).
// tools/fit_summary.h gives the few lines for stdout.

#include <string>
#include <vector>

#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// How much the overlays magnify residual lines, so that sub-pixel residuals on a 2000-pixel
// image can be seen: the RMS residual is drawn as about 3 % of the image's larger side,
// rounded down to 1, 2 or 5 times a power of ten, within [20, 10000]; 20 when the RMS is not
// a positive number. Every overlay's caption states its factor.
double overlay_residual_magnification(double rms_px, double image_size_px);

// A self-contained HTML5 page (inline CSS and SVG, no scripts, no external resources):
//   summary     (<section id="summary">): RMS CAD -> fitted, matched and unmatched traces,
//               rounds, solver iterations, time, determined/held parameters;
//   per photo   (<svg class="overlay">, viewBox = the image in pixels, v down, the centre of
//               the top-left pixel at (0, 0)): detected traces as blue dots, the CAD
//               prediction as hollow grey circles, the fitted prediction as red crosses, and
//               a line from each matched detection toward its fitted prediction, magnified
//               by overlay_residual_magnification(RMS of all residuals, larger image side);
//   residuals   (<svg class="scatter">): detected - fitted, du against dv in px (dv down, as
//               in the image), with the RMS circle; (<svg class="histogram">) the residual
//               magnitudes;
//   deviations  (<table id="deviations">): per facet, normal and distance deviation from
//               CAD +- sigma; a cell beyond 3 sigma has class "beyond-3-sigma"; the
//               facet's matched traces, class "few-traces" below kFewTraces;
//   parameters  (<table id="parameters">): value +- sigma, prior sigma, determined or held;
//   log         (<ol id="log">): one line per round.
// All text (title, facet and parameter names, log lines) is escaped; bytes that are not
// valid UTF-8 become U+FFFD. Non-finite numbers print as an en dash and are not drawn.
// photo_backgrounds: per photo, an image URI drawn behind its overlay (tools/
// report_background.h); missing or empty entries draw none. A crowded part of an overlay
// (report::crowded_window) is outlined and shown again, zoomed, beside it.
std::string reconstruct_report_html(const ReconstructResult& result, const std::string& title,
                                    const std::vector<std::string>& photo_backgrounds = {});

}  // namespace facetlab::inverse
