#include "vision/overlay.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/math.h"

namespace facetlab::vision {
namespace {

const cv::Scalar kTraceColour(80, 220, 80);       // green (BGR)
const cv::Scalar kSaturatedColour(60, 60, 255);   // red
const cv::Scalar kProtrusionColour(255, 200, 0);  // cyan-blue
const cv::Scalar kTextColour(255, 255, 255);
const cv::Scalar kHoleColour(0, 200, 255);   // orange
const cv::Scalar kMaskColour(255, 80, 255);  // magenta

// asinh(x / (3 noise)) scaled so the brightest trace reaches white: faint traces a few
// noise sigmas up stay visible next to saturated ones.
cv::Mat tone_map(const DetectionResult& result) {
  const double softening = 3.0 * std::max(1e-6, result.background.median_noise);
  double top = 0;
  cv::minMaxLoc(result.residual, nullptr, &top);
  const double scale = 255.0 / std::asinh(std::max(top, softening) / softening);
  cv::Mat gray(result.residual.size(), CV_8U);
  for (int y = 0; y < gray.rows; ++y) {
    const float* r = result.residual.ptr<float>(y);
    uchar* g = gray.ptr<uchar>(y);
    for (int x = 0; x < gray.cols; ++x) {
      g[x] = cv::saturate_cast<uchar>(scale * std::asinh(std::max(0.0f, r[x]) / softening));
    }
  }
  cv::Mat colour;
  cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
  return colour;
}

// The legend's band below the photo, so that it never hides a trace: 5 entries in 2 columns.
int legend_band_px(int line_px, double font) {
  const int pad = line_px * 4;
  const int row = static_cast<int>(22 * font) + pad;
  return 4 * row + 2 * pad;
}

// Draws the legend into the band that starts at row `top` of the canvas.
void draw_legend(cv::Mat& canvas, int top, int line_px, double font) {
  const int pad = line_px * 4;
  const int row = static_cast<int>(22 * font) + pad;
  const int column = std::max(canvas.cols / 2, 1);
  canvas(cv::Rect(0, top, canvas.cols, canvas.rows - top)).setTo(cv::Scalar(0, 0, 0));
  auto entry = [&](int i, const cv::Scalar& colour, const std::string& text) {
    const cv::Point at(2 * pad + (i / 3) * column, top + pad + row * (i % 3 + 1) - pad / 2);
    cv::circle(canvas, at - cv::Point(0, row / 4), row / 4, colour, line_px, cv::LINE_AA);
    cv::putText(canvas, text, at + cv::Point(row / 2, 0), cv::FONT_HERSHEY_SIMPLEX, font,
                kTextColour, line_px, cv::LINE_AA);
  };
  entry(0, kTraceColour, "trace (id), circle = 3 size sigmas");
  entry(1, kSaturatedColour, "saturated trace (centre fitted on flank)");
  entry(2, kProtrusionColour, "protrusion direction (arrow)");
  entry(3, kHoleColour, "laser hole (ignored)");
  entry(4, kMaskColour, "mask outline (inside ignored)");
}

// What the detector did not look at: the laser hole's circle and the outline of the
// caller's mask, so that a person sees at once whether they sit where they should.
void draw_ignored(cv::Mat& image, const DetectionResult& result, int line_px) {
  if (result.hole && result.hole->radius_px > 0) {
    cv::circle(image, cv::Point(cvRound(result.hole->u * 16), cvRound(result.hole->v * 16)),
               cvRound(result.hole->radius_px * 16), kHoleColour, line_px, cv::LINE_AA, 4);
  }
  if (!result.mask.empty() && result.mask.size() == image.size()) {
    cv::Mat binary;
    cv::compare(result.mask, 0, binary, cv::CMP_GT);
    std::vector<std::vector<cv::Point>> outlines;
    cv::findContours(binary, outlines, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(image, outlines, -1, kMaskColour, line_px, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat draw_overlay(const DetectionResult& result,
                     const std::vector<std::vector<Protrusion>>& protrusions) {
  cv::Mat image = tone_map(result);
  // Lines and text scale with the image so a 12-Mpx photo stays readable when shrunk.
  const int line_px = std::max(1, std::max(image.cols, image.rows) / 1500);
  const double font = 0.4 * line_px;
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    const Trace& t = result.traces[i];
    const cv::Scalar colour = t.saturated ? kSaturatedColour : kTraceColour;
    const double radius =
        std::max(4.0, 3.0 * t.size_sigma_px + (t.saturated ? std::sqrt(t.saturated_px / kPi) : 0));
    const cv::Point centre(cvRound(t.u * 16), cvRound(t.v * 16));
    cv::circle(image, centre, cvRound(radius * 16), colour, line_px, cv::LINE_AA, 4);
    cv::putText(image, std::to_string(t.id),
                cv::Point(cvRound(t.u + radius + 2), cvRound(t.v - radius - 2)),
                cv::FONT_HERSHEY_SIMPLEX, font, colour, line_px, cv::LINE_AA);
    if (i >= protrusions.size()) continue;
    for (const auto& p : protrusions[i]) {
      const cv::Point2d from(t.u + radius * std::cos(p.angle_rad),
                             t.v + radius * std::sin(p.angle_rad));
      const cv::Point2d to(t.u + (radius + 20 * line_px) * std::cos(p.angle_rad),
                           t.v + (radius + 20 * line_px) * std::sin(p.angle_rad));
      cv::arrowedLine(image, from, to, kProtrusionColour, line_px, cv::LINE_AA, 0, 0.3);
    }
  }
  draw_ignored(image, result, line_px);
  cv::Mat canvas(image.rows + legend_band_px(line_px, font), image.cols, image.type());
  image.copyTo(canvas(cv::Rect(0, 0, image.cols, image.rows)));
  draw_legend(canvas, image.rows, line_px, font);
  return canvas;
}

std::string overlay_png(const DetectionResult& result,
                        const std::vector<std::vector<Protrusion>>& protrusions) {
  std::vector<uchar> bytes;
  cv::imencode(".png", draw_overlay(result, protrusions), bytes);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace facetlab::vision
