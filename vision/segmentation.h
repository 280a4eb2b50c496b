#pragma once

// Segmentation of a screen photo into candidate traces (thesis ch. 4.4): the pixels to
// ignore, the background-subtracted residual, a matched-filter SNR threshold with
// hysteresis, and the 8-connected components grown from its seeds.

#include <opencv2/core.hpp>
#include <vector>

#include "vision/detector_planes.h"

namespace facetlab::vision::detail {

// Non-zero where the caller's mask or the laser hole says to ignore; empty when nothing is
// ignored.
cv::Mat ignored_pixels(cv::Size size, const DetectOptions& options);

// Flags before detection: kNearSaturation (a 3x3 dilation of the saturated pixels) and
// kIgnored.
cv::Mat initial_flags(const cv::Mat& saturated, const cv::Mat& ignored);

// A Gaussian smoothing kernel of sigma_px (+-2 sigma wide, *kernel_size gets its size) and
// its noise gain: the variance of a filtered white-noise pixel over the unfiltered one.
double smoothing_noise_factor(double sigma_px, int* kernel_size);

// residual = values - background level; `residual` may be `values` itself.
void subtract_background(const cv::Mat& values, const Background& background, cv::Mat& residual);

// Sets `grow_bit` in `flags` where the residual filtered by a Gaussian of sigma_px exceeds
// grow_level x its filtered noise, and `seed_bit` above seed_level x; saturated pixels get
// both, ignored pixels neither. The seed pixels are appended to *seeds when given.
void threshold_filtered(const cv::Mat& residual, const Background& background,
                        const cv::Mat& saturated, double sigma_px, double seed_level,
                        double grow_level, uchar seed_bit, uchar grow_bit, cv::Mat& flags,
                        std::vector<cv::Point>* seeds);

// Hysteresis: 8-connected components grown from the seeds through kGrow pixels, each
// marked kMember in `flags`.
std::vector<Component> grow_components(const std::vector<cv::Point>& seeds, cv::Mat& flags);

}  // namespace facetlab::vision::detail
