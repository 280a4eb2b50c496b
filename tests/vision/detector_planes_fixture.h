#pragma once

// A noise-free residual image with a flat background noise, wrapped in the planes the
// detector's stages read (vision/detector_planes.h), for tests of one stage at a time.

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "vision/background.h"
#include "vision/detector_planes.h"

namespace facetlab::vision::testing {

struct PlanesFixture {
  cv::Mat residual;   // CV_32F
  cv::Mat flags;      // CV_8U, detail::k* bits
  cv::Mat saturated;  // CV_8U
  Background background;
  detail::Planes planes;

  // Background noise noise_dn everywhere; photon noise negligible (a huge gain).
  PlanesFixture(const cv::Mat& residual_dn, double noise_dn)
      : residual(residual_dn.clone()),
        flags(cv::Mat::zeros(residual_dn.size(), CV_8U)),
        saturated(cv::Mat::zeros(residual_dn.size(), CV_8U)) {
    BackgroundOptions options;
    options.noise_floor = noise_dn;
    background = estimate_background(cv::Mat::zeros(residual_dn.size(), CV_32F),
                                     cv::Mat::zeros(residual_dn.size(), CV_8U), options);
    planes.residual = &residual;
    planes.background = &background;
    planes.flags = &flags;
    planes.saturated = &saturated;
    planes.gain = 1e12;
  }

  // The pixels above threshold_dn as one component, flagged kMember.
  detail::Component component_above(double threshold_dn) {
    detail::Component c;
    for (int y = 0; y < residual.rows; ++y) {
      for (int x = 0; x < residual.cols; ++x) {
        if (residual.at<float>(y, x) > threshold_dn) c.pixels.emplace_back(x, y);
      }
    }
    c.box = cv::boundingRect(c.pixels);
    c.own = cv::Mat::zeros(c.box.size(), CV_8U);
    for (const auto& p : c.pixels) {
      c.own.at<uchar>(p - c.box.tl()) = 1;
      flags.at<uchar>(p) |= detail::kMember;
    }
    return c;
  }

  // Pixels at or above level_dn clip: saturated, and they and their 8 neighbours flagged
  // kNearSaturation (as the detector's initial flags do).
  void saturate_above(float level_dn) {
    saturated = residual >= level_dn;
    cv::Mat near;
    cv::dilate(saturated, near, cv::Mat::ones(3, 3, CV_8U));
    for (int y = 0; y < near.rows; ++y) {
      for (int x = 0; x < near.cols; ++x) {
        if (near.at<uchar>(y, x)) flags.at<uchar>(y, x) |= detail::kNearSaturation;
      }
    }
    cv::min(residual, level_dn, residual);
  }
};

// Sum of point-sampled circular Gaussians (amplitude, centre, sigma; pixel (x, y) at its
// centre), the detector's blend model exactly.
struct PointGaussian {
  double amplitude, u, v, sigma_px;
};

inline cv::Mat point_gaussians(cv::Size size, const std::vector<PointGaussian>& spots) {
  cv::Mat out = cv::Mat::zeros(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      double sum = 0;
      for (const auto& s : spots) {
        const double d2 = (x - s.u) * (x - s.u) + (y - s.v) * (y - s.v);
        sum += s.amplitude * std::exp(-0.5 * d2 / (s.sigma_px * s.sigma_px));
      }
      out.at<float>(y, x) = static_cast<float>(sum);
    }
  }
  return out;
}

}  // namespace facetlab::vision::testing
