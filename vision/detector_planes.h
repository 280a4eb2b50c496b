#pragma once

// The per-pixel state the trace detector's stages share (trace_detector.cc): the flag
// bits, a connected component, the planes a measurement reads, and the light of one trace
// in a patch. Internal to the detector, not part of vision's interface.

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "vision/background.h"
#include "vision/trace_detector.h"

namespace facetlab::vision::detail {

// |(a, b)| for pixel offsets: std::hypot guards against overflow that pixel coordinates
// cannot reach, at several times the cost, in the per-pixel loops.
inline double length(double a, double b) {
  return std::sqrt(a * a + b * b);
}

// Per-pixel flags, one byte for all the per-pixel state of the detection (a 12-Mpx photo
// makes every full-resolution plane 12 MB per byte per pixel, and on a VM first touching
// fresh memory costs more than the arithmetic).
constexpr uchar kNearSaturation = 1;  // at or next to a saturated pixel
constexpr uchar kIgnored = 2;         // mask or laser hole
constexpr uchar kGrow = 4;            // filtered SNR above the grow level (or saturated)
constexpr uchar kSeed = 8;            // filtered SNR above the seed level (or saturated)
constexpr uchar kMember = 16;         // pixel of a detected component
constexpr uchar kUnusable = kNearSaturation | kIgnored;

struct Component {
  std::vector<cv::Point> pixels;
  cv::Rect box;
  cv::Mat own;  // CV_8U, box size: 1 on the component's pixels
  bool contains(int x, int y) const {
    return box.contains(cv::Point(x, y)) && own.at<uchar>(y - box.y, x - box.x) != 0;
  }
};

// Everything the measurement of one component needs, shared by all components.
struct Planes {
  const cv::Mat* residual = nullptr;  // CV_32F
  const Background* background = nullptr;
  const cv::Mat* flags = nullptr;      // CV_8U, the k* bits above
  const cv::Mat* saturated = nullptr;  // CV_8U
  double gain = 1;
};

inline double noise_of(const Planes& planes, int x, int y) {
  return noise_at(*planes.background, x, y);
}

inline double variance_at(const Planes& planes, int x, int y, double signal) {
  return pixel_variance(noise_of(planes, x, y), signal, planes.gain);
}

inline bool unusable_at(const Planes& planes, int x, int y) {
  return (planes.flags->at<uchar>(y, x) & kUnusable) != 0;
}

// A pixel of another component (which a trace's window must not take).
inline bool other_component(const Planes& planes, const Component& own, int x, int y) {
  return (planes.flags->at<uchar>(y, x) & kMember) && !own.contains(x, y);
}

// The light of one trace in a patch of the image: the residual itself for a trace alone
// in its component, or the residual shared out among touching traces (vision/deblend.h).
struct TraceImage {
  cv::Mat values;    // CV_32F, background subtracted
  cv::Mat window;    // CV_8U, same size: non-zero where the measurement may look
  cv::Mat share;     // CV_32F fraction of each pixel given to this trace; empty: all of it
  cv::Point origin;  // image coordinates of values(0, 0)

  float value(int x, int y) const { return values.at<float>(y - origin.y, x - origin.x); }
  bool in_window(int x, int y) const { return window.at<uchar>(y - origin.y, x - origin.x) != 0; }
  double share_at(int x, int y) const {
    return share.empty() ? 1.0 : share.at<float>(y - origin.y, x - origin.x);
  }
  // var of the shared value: the share of the pixel's variance, squared.
  double variance(const Planes& planes, int x, int y) const {
    const double s = share_at(x, y);
    return s * s * variance_at(planes, x, y, value(x, y) / std::max(s, 1e-6));
  }
};

}  // namespace facetlab::vision::detail
