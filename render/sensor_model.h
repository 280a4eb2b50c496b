#pragma once

// The camera sensor that turns the light on the screen into a photograph: exposure, shot
// noise, saturation, read noise, black level, quantisation and gamma, with optional laser
// speckle (thesis ch. 4.4 photographs of exit beams on the screen; docs/rendering.md).
//
// Units: the renderer's light image is radiant flux per pixel in W (the flux whose screen
// light the pixel sees). Photo-electrons = flux_W x exposure_s x gain_e_per_j, where the
// gain lumps screen albedo, the lens's collection, filters and quantum efficiency into one
// number of photo-electrons per joule of beam energy reaching the screen. Digital numbers
// (DN) = black_level_dn + electrons x dn_per_e.

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <string>

namespace facetlab::render {

struct SensorSettings {
  double exposure_s = 0.01;
  double gain_e_per_j = 2.5e12;   // photo-electrons per joule of beam energy on the screen
  double full_well_e = 20000.0;   // the well saturates here
  double read_noise_e = 5.0;      // Gaussian, standard deviation in electrons
  double black_level_dn = 16.0;   // offset added to every pixel, DN of the output bit depth
  int bits = 16;                  // 8 or 16
  double dn_per_e = 0.0;          // 0: full well maps to the top DN ((2^bits - 1 - black) / well)
  double gamma = 1.0;             // 1: linear; else DN above black encoded as x^(1/gamma)
  bool noise = true;              // shot (Poisson) and read (Gaussian) noise
  double speckle_grain_px = 0.0;  // > 0: multiplicative laser speckle of this grain size
};

// Throws InputError ("sensor: FIELD: problem") for settings that cannot make an image.
void validate_sensor(const SensorSettings& sensor);

// The conversion gain in use: the explicit dn_per_e, or the one that maps the full well to
// the top of the output range.
double effective_dn_per_e(const SensorSettings& sensor);
double max_dn(const SensorSettings& sensor);  // 2^bits - 1

// Fully developed speckle: |complex Gaussian field smoothed by a Gaussian of sigma
// grain_px|^2, scaled to mean 1 over the image. Its one-point distribution is exponential
// (mean 1, variance 1), with a correlation length of about grain_px.
cv::Mat speckle_pattern(cv::Size size, double grain_px, std::mt19937_64& rng);

// Photo-electrons (mean, before noise; CV_64F) -> digital image (CV_8U or CV_16U):
// Poisson shot noise, clip at the full well, Gaussian read noise, black level,
// conversion gain, gamma, rounding and clipping to [0, 2^bits - 1]. With noise off it is
// deterministic and needs no random numbers.
cv::Mat electrons_to_image(const cv::Mat& electrons, const SensorSettings& sensor,
                           std::mt19937_64& rng);

// The settings as JSON-friendly text for the truth file and --help ("on"/"off").
const char* on_off(bool value);

}  // namespace facetlab::render
