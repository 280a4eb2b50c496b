#pragma once

// The photo renderer: a forward simulation (forward::TraceResult) photographed by the
// rig's camera, with the truth known (thesis ch. 4.4, Fig. 4.4 bottom: the exit beams' spots
// on the screen as the camera sees them).
//
// Each exit beam with a screen trace is drawn at its true projected shape: its cross-
// section (uniform irradiance) is cut into small triangles (cells of <= max_cell_px in the
// image), each carried along the beam to the rig's screen and projected through the
// camera (lens distortion included), and its energy is put at its centroid, shared among
// the four nearest pixels bilinearly (which keeps the energy centroid exact). The screen's scatter
// and the lens defocus are a Gaussian of blur_sigma_px applied to each trace in its own
// box. Light landing in the laser hole passes through the screen and is lost; light
// leaving the image is counted, never silently dropped:
//   flux on the screen = image + outside + hole + masked   (per trace and in total).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "forward/trace_result.h"
#include "render/beam_profile.h"
#include "render/sensor_model.h"
#include "rig/rig.h"

namespace facetlab::render {

struct RenderOptions {
  double blur_sigma_px = 1.5;     // screen scatter + defocus, Gaussian sigma in pixels
  double max_cell_px = 1.0;       // longest side of a cross-section cell in the image
  double ambient_e_per_px = 0.0;  // room light on the screen, photo-electrons per pixel
  cv::Mat mask;  // optional CV_8U of the image size: 0 = masked dark (an occluder at the lens)
  // The laser's profile carried to each exit beam (render/beam_profile.h), one per exit
  // beam in order; empty: flat-top (uniform irradiance over every cross-section).
  std::vector<ExitBeamProfile> beam_profiles;
};

// Throws InputError ("render: FIELD: problem").
void validate_render_options(const RenderOptions& options, const rig::Camera& camera);

struct RenderedTrace {
  int exit_beam = -1;      // index in TraceResult::exit_beams
  bool on_screen = false;  // the beam has a screen trace (else: far screen, miss or hole)
  double flux_w = 0.0;     // the beam's flux
  double image_w = 0.0;    // deposited in the image (after blur and mask)
  double outside_w = 0.0;  // fell outside the image, or could not be projected
  double hole_w = 0.0;     // fell into the laser hole
  double masked_w = 0.0;   // fell on masked pixels
  double peak_w = 0.0;     // its brightest pixel (its own light only)
  // Energy centroid of the deposited energy in the image (before speckle, noise and
  // saturation); none when nothing reached the image.
  std::optional<Eigen::Vector2d> pixel;
  bool visible = false;  // centroid in the image and not in the laser hole (nor masked)
};

struct EnergyTotals {
  double screen_w = 0.0;  // flux of all beams with a screen trace
  double image_w = 0.0;
  double outside_w = 0.0;
  double hole_w = 0.0;
  double masked_w = 0.0;
  double not_on_screen_w = 0.0;  // exit beams without a screen trace
};

struct RenderedLight {
  cv::Mat flux_w;  // CV_64F, image size: flux of the traces seen by each pixel, W
  // CV_8U, image size: 1 where the pixel sees the screen outside the hole and is not masked
  // (where ambient light is drawn).
  cv::Mat screen_mask;
  std::vector<RenderedTrace> traces;  // one per exit beam, in exit-beam order
  EnergyTotals totals;
};

// The light of every trace in the image (no sensor effects).
RenderedLight render_light(const rig::Rig& rig, const forward::TraceResult& result,
                           const RenderOptions& options);

// 1 where the pixel's ray meets the screen outside the laser hole and mask != 0.
cv::Mat visible_screen_mask(const rig::Rig& rig, const cv::Mat& mask);

struct Photo {
  cv::Mat image;  // CV_8U or CV_16U
  RenderedLight light;
};

// render_light, then the sensor: electrons = flux x exposure x gain (x speckle) + ambient
// on the visible screen, then electrons_to_image. Deterministic for a seed: one
// std::mt19937_64 seeded with it draws the speckle first, then the noise.
Photo render_photo(const rig::Rig& rig, const forward::TraceResult& result,
                   const RenderOptions& options, const SensorSettings& sensor, std::uint64_t seed);

// The sensor part of render_photo, for light rendered once.
Photo photograph(RenderedLight light, const RenderOptions& options, const SensorSettings& sensor,
                 std::uint64_t seed);

// The exposure (s) at which the brightest pixel of the trace light collects
// fraction x full well (before speckle and ambient light); the sensor's own exposure when
// no light reached the image.
double exposure_for_peak(const RenderedLight& light, const SensorSettings& sensor, double fraction);

// The exposure (s) at which `fraction` (in (0, 1]) of the visible traces saturate: their
// own brightest pixel's mean collects at least the full well (before speckle and ambient
// light). Lab photos of faint beams are exposed so (thesis ch. 4.4): most bright traces
// clip. The sensor's own exposure when no visible trace has light.
double exposure_for_saturated_fraction(const RenderedLight& light, const SensorSettings& sensor,
                                       double fraction);

// The photo-electron image before noise: flux x exposure x gain x speckle + ambient.
cv::Mat mean_electrons(const RenderedLight& light, const RenderOptions& options,
                       const SensorSettings& sensor, std::mt19937_64& rng);

}  // namespace facetlab::render
