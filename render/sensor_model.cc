#include "render/sensor_model.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "util/error.h"

namespace facetlab::render {
namespace {

void require(bool ok, const std::string& field, const std::string& problem) {
  if (!ok) throw InputError(located("sensor", field, problem));
}

// A Poisson draw of a mean this far above the full well lies above the well with
// certainty (the mean minus 30 standard deviations still exceeds it), so larger means are
// drawn at this one: the well clips either way, and the draw stays inside long long.
double capped_mean_e(double mean_e, double full_well_e) {
  const double cap = 2.0 * full_well_e + 30.0 * std::sqrt(2.0 * full_well_e) + 1000.0;
  return std::min(mean_e, cap);
}

double encode_gamma(double dn, const SensorSettings& sensor) {
  if (sensor.gamma == 1.0) return dn;
  const double span = max_dn(sensor) - sensor.black_level_dn;
  const double above = std::clamp((dn - sensor.black_level_dn) / span, 0.0, 1.0);
  return sensor.black_level_dn + span * std::pow(above, 1.0 / sensor.gamma);
}

}  // namespace

const char* on_off(bool value) {
  return value ? "on" : "off";
}

double max_dn(const SensorSettings& sensor) {
  return sensor.bits == 8 ? 255.0 : 65535.0;
}

void validate_sensor(const SensorSettings& sensor) {
  require(sensor.bits == 8 || sensor.bits == 16, "bits",
          std::to_string(sensor.bits) + " is not 8 or 16");
  require(std::isfinite(sensor.exposure_s) && sensor.exposure_s > 0, "exposure_s",
          "must be a positive number of seconds");
  require(std::isfinite(sensor.gain_e_per_j) && sensor.gain_e_per_j > 0, "gain_e_per_j",
          "must be a positive number of electrons per joule");
  require(std::isfinite(sensor.full_well_e) && sensor.full_well_e >= 1, "full_well_e",
          "must be at least 1 electron");
  require(std::isfinite(sensor.read_noise_e) && sensor.read_noise_e >= 0, "read_noise_e",
          "must be >= 0 electrons");
  require(std::isfinite(sensor.black_level_dn) && sensor.black_level_dn >= 0 &&
              sensor.black_level_dn < max_dn(sensor),
          "black_level_dn", "must lie in [0, 2^bits - 1)");
  require(std::isfinite(sensor.dn_per_e) && sensor.dn_per_e >= 0, "dn_per_e",
          "must be >= 0 (0 = the full well fills the range)");
  require(std::isfinite(sensor.gamma) && sensor.gamma > 0, "gamma", "must be positive");
  require(std::isfinite(sensor.speckle_grain_px) && sensor.speckle_grain_px >= 0 &&
              sensor.speckle_grain_px <= 1000,
          "speckle_grain_px", "must lie in [0, 1000] px (0 = no speckle)");
}

double effective_dn_per_e(const SensorSettings& sensor) {
  if (sensor.dn_per_e > 0) return sensor.dn_per_e;
  return (max_dn(sensor) - sensor.black_level_dn) / sensor.full_well_e;
}

cv::Mat speckle_pattern(cv::Size size, double grain_px, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  cv::Mat real(size, CV_64F);
  cv::Mat imaginary(size, CV_64F);
  for (int v = 0; v < size.height; ++v) {
    double* re = real.ptr<double>(v);
    double* im = imaginary.ptr<double>(v);
    for (int u = 0; u < size.width; ++u) {
      re[u] = normal(rng);
      im[u] = normal(rng);
    }
  }
  // A smoothed circular complex Gaussian field is still circular Gaussian, so its
  // intensity is exponential; the smoothing sets the grain.
  cv::GaussianBlur(real, real, cv::Size(0, 0), grain_px, grain_px, cv::BORDER_REFLECT);
  cv::GaussianBlur(imaginary, imaginary, cv::Size(0, 0), grain_px, grain_px, cv::BORDER_REFLECT);
  cv::Mat intensity = real.mul(real) + imaginary.mul(imaginary);
  const double mean = cv::mean(intensity)[0];
  if (mean > 0) intensity /= mean;
  return intensity;
}

cv::Mat electrons_to_image(const cv::Mat& electrons, const SensorSettings& sensor,
                           std::mt19937_64& rng) {
  validate_sensor(sensor);
  CV_Assert(electrons.type() == CV_64F);
  const double dn_per_e = effective_dn_per_e(sensor);
  const double top = max_dn(sensor);
  std::poisson_distribution<long long> poisson;
  std::normal_distribution<double> read(0.0, sensor.read_noise_e);
  cv::Mat out(electrons.size(), sensor.bits == 8 ? CV_8U : CV_16U);
  // Setting up a Poisson law costs logarithms; a flat background repeats the same mean.
  double poisson_mean = -1.0;
  for (int v = 0; v < electrons.rows; ++v) {
    const double* row = electrons.ptr<double>(v);
    for (int u = 0; u < electrons.cols; ++u) {
      double e = std::max(0.0, row[u]);
      if (sensor.noise && e > 0) {
        const double mean = capped_mean_e(e, sensor.full_well_e);
        if (mean != poisson_mean) {
          poisson.param(std::poisson_distribution<long long>::param_type(mean));
          poisson_mean = mean;
        }
        e = static_cast<double>(poisson(rng));
      }
      e = std::min(e, sensor.full_well_e);
      if (sensor.noise && sensor.read_noise_e > 0) e += read(rng);
      const double dn = encode_gamma(sensor.black_level_dn + e * dn_per_e, sensor);
      const double clipped = std::clamp(std::round(dn), 0.0, top);
      if (sensor.bits == 8) {
        out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(clipped);
      } else {
        out.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(clipped);
      }
    }
  }
  return out;
}

}  // namespace facetlab::render
