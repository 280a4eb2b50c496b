#pragma once

// Finds the beam traces in a screen photograph (thesis ch. 4.4, Fig. 4.4, 8.1): bright,
// often saturated spots of any shape over a dynamic range of 10^4 and more, some touching.
//
// Pipeline: background and noise (background.h) -> SNR of the background-subtracted image
// after a small Gaussian matched filter (in strips, never stored whole) -> hysteresis
// threshold (seed at min_snr, grow down to grow_snr) -> connected components -> touching
// traces split where the dip between two maxima is significant (a flooding watershed on a
// lightly smoothed copy) -> sub-pixel centres:
//   * unsaturated: intensity-weighted first moments of the background-subtracted image in
//     a soft-edged circular window large enough for the whole trace (its pixels above a
//     fifth of the peak + a margin), re-centred until it stops moving: the energy centroid
//     the renderer's truth uses, whatever the trace's shape (no binary blob centroid);
//   * saturated: the same moments with the clipped pixels at their values (a clipped flat
//     top keeps its centroid); an elliptical Gaussian fitted to the unsaturated flank
//     (Levenberg-Marquardt, cv::solve) fills in the hidden flux, and is the fallback;
//     every estimate is checked for plausibility;
//   * touching, overlapping little: the light shared out by symmetric, monotonic templates
//     and each share measured as above; overlapping much: circular Gaussians fitted jointly.
// Uncertainties propagate per-pixel variance = background noise^2 + signal / gain.

#include <optional>
#include <string>
#include <vector>

#include "vision/background.h"

namespace facetlab::vision {

struct PixelCircle {
  double u = 0, v = 0, radius_px = 0;
};

struct DetectOptions {
  // Seed: matched-filter SNR a trace must reach somewhere. 6 keeps pure-noise detections
  // near 0.01 per Mpx (5 gives about 0.5 per Mpx), while a spot of peak SNR 10 reaches 20+.
  double min_snr = 6.0;
  double grow_snr = 2.5;  // hysteresis: the trace extends while the SNR stays above this
  double smoothing_sigma_px = 1.0;
  // Electrons per DN of the linear scale, for photon noise. 0: estimated from the
  // background, assuming it is photon-limited above black_level_dn.
  double gain_e_per_dn = 0.0;
  double black_level_dn = 0.0;
  int min_area_px = 3;
  // A second maximum is its own trace when the dip to the saddle exceeds both this many
  // noise sigmas and this fraction of its peak.
  double split_sigma = 3.0;
  double split_fraction = 0.03;
  double split_smoothing_sigma_px = 0.7;
  // Touching traces whose saddle exceeds this fraction of a peak are fitted jointly as
  // Gaussians; the others are shared out by symmetric templates and measured by moments.
  double blend_fit_saddle_fraction = 0.3;
  // The moment window reaches this far beyond the trace's pixels above a fifth of its peak
  // (the blurred edge of a polygonal trace; spot_moments.cc, moments_radius).
  double window_margin_px = 2.0;
  cv::Mat mask;                     // CV_8U, image size; non-zero pixels are ignored
  std::optional<PixelCircle> hole;  // the laser hole, ignored
  BackgroundOptions background;
  bool refine_background = false;  // second background pass with the traces masked
  // Bounded work: a photo with more of its pixels saturated, or standing above the grow
  // threshold, is refused (DetectionResult::refusal) before any per-trace work. Real
  // screen photos have traces on a few per cent of the pixels; a photo whose noise the
  // background model misjudges (noise clipped at black, say) would flag most of them; with
  // most pixels saturated the photo says nothing about the traces.
  double max_saturated_fraction = 0.5;
  double max_signal_fraction = 0.25;
  // Larger components are measured whole, without splitting them into touching traces
  // (the split and the templates cost grows with pixels x traces).
  int max_split_pixels = 200000;
};

// kSaturatedMoments: moments with the clipped pixels at their values (a saturated trace).
enum class CentroidMethod { kMoments, kGaussianFit, kBlendFit, kSaturatedMoments };

struct Trace {
  int id = 0;
  double u = 0, v = 0;  // centre, pixels
  double sigma_u_px = 0, sigma_v_px = 0;
  double sigma_px = 0;  // RMS of the two, the detections file's sigma_px
  double flux = 0;      // linear DN, background subtracted
  double flux_sigma = 0;
  bool saturated = false;
  int saturated_px = 0;
  int area_px = 0;                      // pixels of the trace above the grow threshold
  double m_uu = 0, m_vv = 0, m_uv = 0;  // central second moments, px^2
  double peak_snr = 0;                  // brightest background-subtracted pixel / background noise
  double size_sigma_px = 0;             // sqrt of the mean second moment: the trace's radius scale
  CentroidMethod method = CentroidMethod::kMoments;
  bool blended = false;
};

struct DetectionResult {
  std::vector<Trace> traces;
  Background background;
  cv::Mat residual;   // CV_32F: linear image - background
  cv::Mat saturated;  // CV_8U: the linear image's saturated pixels (shared, not copied)
  cv::Mat ignored;    // CV_8U: mask | hole (non-zero = ignored); empty when neither is given
  cv::Mat mask;       // the caller's mask (DetectOptions::mask, shared), for the overlay
  std::optional<PixelCircle> hole;  // the laser hole that was ignored
  // CV_8U per-pixel flags of the detection; non-zero & 16: the pixel belongs to a
  // detected component (1: near saturation, 2: ignored, 4 / 8: above the grow / seed SNR).
  cv::Mat components;
  double gain_e_per_dn = 0;
  double saturation_level = 0;
  double saturated_fraction = 0;  // of the pixels not ignored
  // Non-empty when the photo was refused (no traces then): why, in words.
  std::string refusal;
};

DetectionResult detect_traces(const LinearImage& image, const DetectOptions& options);
// The same, consuming the image: its values become the residual in place, which saves a
// full-resolution float plane (48 MB for 12 Mpx) when the caller needs the image no more.
DetectionResult detect_traces(LinearImage&& image, const DetectOptions& options);

// Per-pixel variance of a background-subtracted value: background noise^2 plus photon
// noise of the signal.
inline double pixel_variance(double noise_dn, double signal_dn, double gain_e_per_dn) {
  return noise_dn * noise_dn + (signal_dn > 0 ? signal_dn / gain_e_per_dn : 0.0);
}

}  // namespace facetlab::vision
