#pragma once

// The protrusions of thesis ch. 8: faint streaks leaving a trace, the visible parts of the
// edge-ray traces (thesis Fig. 8.1, 8.11). Their directions in the image are features for
// matching detections to simulated beams (seed 8.4: "lines tangent to the observed
// protrusions").
//
// Method, per trace: distances are measured on the ellipse of the trace's own second
// moments (rho, a plain distance for a round trace), so that an elongated trace's outline is
// a ring. An annulus in rho just outside the trace's core (from where its median profile
// per ring meets the noise); that profile is subtracted, leaving what does not follow the
// trace's shape; the remainder is binned by angle (from +u toward +v) into an angular
// profile whose significant peaks (parabolic interpolation) are the streaks. Each direction
// is then refined in a strip along it: the intensity-weighted offset across the strip at
// each distance, divided by the distance, averaged with inverse-variance weights,
// re-centred until it stops. A streak must still be significant in the outer two thirds
// of the annulus (it leaves the trace; a polygon's corner stays by its edge). Other
// traces' light (their moment ellipses out to where their profile meets the noise),
// ignored and saturated pixels take no part.

#include <vector>

#include "util/math.h"
#include "vision/trace_detector.h"

namespace facetlab::vision {

struct Protrusion {
  double angle_rad = 0;  // in the image, from +u toward +v, in (-pi, pi]
  double strength = 0;   // streak flux in the annulus / the trace's flux
  double snr = 0;        // significance of the streak flux in the annulus
  double flux = 0;       // linear DN in the annulus
};

struct ProtrusionOptions {
  int angle_bins = 180;
  double min_snr = 5.0;
  // ... and this in the outer two thirds of the annulus: a streak leaves the trace.
  double min_outer_snr = 3.0;
  double min_separation_rad = 20.0 * kPi / 180.0;
  double annulus_width_px = 15.0;
  double core_sigmas = 3.0;  // the annulus starts this many size sigmas out ...
  double min_inner_radius_px = 3.0;
  double other_trace_sigmas = 4.0;  // other traces' discs: this many size sigmas + 2 px
  int max_per_trace = 8;
  double strip_half_width_px = 3.0;  // refinement strip: covers a streak of sigma <= 1.5 px
};

// One list per trace of result.traces, in the same order.
std::vector<std::vector<Protrusion>> find_protrusions(const DetectionResult& result,
                                                      const cv::Mat& saturated,
                                                      const ProtrusionOptions& options);

}  // namespace facetlab::vision
