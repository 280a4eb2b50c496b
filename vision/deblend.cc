#include "vision/deblend.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "vision/trace_measurement.h"

namespace facetlab::vision::detail {
namespace {

// Bilinear sample of a patch at (x, y) in patch coordinates; 0 outside (beyond the window
// margin a trace's light has fallen to the noise).
double sample(const cv::Mat& patch, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= patch.cols || y0 + 1 >= patch.rows) return 0.0;
  const double s = x - x0, t = y - y0;
  const float* r0 = patch.ptr<float>(y0);
  const float* r1 = patch.ptr<float>(y0 + 1);
  return (1 - t) * ((1 - s) * r0[x0] + s * r0[x0 + 1]) + t * ((1 - s) * r1[x0] + s * r1[x0 + 1]);
}

}  // namespace

// A trace's template about `centre` (patch coordinates): min(I(x), I(2 centre - x)), the
// light symmetric about the centre, then made to fall monotonically outward along each
// ray (each pixel at most its neighbour one step nearer the centre), so that a template
// does not climb into a neighbour's peak, nor through its reflection into a third trace
// in line. Zero outside the window.
cv::Mat symmetric_template(const cv::Mat& light, const cv::Mat& window, cv::Point2d centre) {
  cv::Mat out = cv::Mat::zeros(light.size(), CV_32F);
  std::vector<std::pair<double, int>> order;
  for (int y = 0; y < light.rows; ++y) {
    for (int x = 0; x < light.cols; ++x) {
      if (!window.at<uchar>(y, x)) continue;
      const double mirror = sample(light, 2 * centre.x - x, 2 * centre.y - y);
      out.at<float>(y, x) =
          static_cast<float>(std::max(0.0, std::min<double>(light.at<float>(y, x), mirror)));
      const double dx = x - centre.x, dy = y - centre.y;
      order.emplace_back(dx * dx + dy * dy, y * light.cols + x);
    }
  }
  std::sort(order.begin(), order.end());
  for (const auto& [d2, index] : order) {
    if (d2 < 2.0) continue;  // the centre's own pixels have no nearer neighbour
    const int x = index % light.cols, y = index / light.cols;
    const double d = std::sqrt(d2);
    const int px = static_cast<int>(std::lround(x - (x - centre.x) / d));
    const int py = static_cast<int>(std::lround(y - (y - centre.y) / d));
    const float parent =
        (px >= 0 && py >= 0 && px < light.cols && py < light.rows) ? out.at<float>(py, px) : 0.0f;
    out.at<float>(y, x) = std::min(out.at<float>(y, x), parent);
  }
  return out;
}

// Touching traces shared out with symmetric templates (the SDSS deblender's idea): trace
// k's template at x is min(I(x), I(2 c_k - x)), the part of the light that is symmetric
// about its centre; each pixel's light goes to the traces in proportion to their
// templates (to the nearest centre where no template has any), and each trace's share is
// measured like a trace alone. The centres come from the shares and the shares from the
// centres, three rounds. A Gaussian model would bias the centres of the polygonal traces
// of real stones (thesis ch. 8.1); the templates only assume each trace is roughly point-
// symmetric, and where a neighbour's light overlaps they need that only of its far side.
std::vector<Trace> deblend(const Planes& planes, const Component& own,
                           const std::vector<std::vector<cv::Point>>& regions,
                           const std::vector<RegionSummary>& summaries, double margin_px) {
  const auto count = regions.size();
  double reach = margin_px;
  for (std::size_t k = 0; k < count; ++k) {
    reach = std::max(reach, moments_radius(summaries[k], margin_px, summaries[k].saturated_px > 0) -
                                summaries[k].extent_px);
  }
  cv::Mat window;
  const cv::Rect patch = grown_window(planes, own, static_cast<int>(std::ceil(reach)) + 1, &window);
  const cv::Mat light = (*planes.residual)(patch);
  std::vector<cv::Point2d> centre(count);
  for (std::size_t k = 0; k < count; ++k) {
    centre[k] = {summaries[k].centroid_u - patch.x, summaries[k].centroid_v - patch.y};
  }
  std::vector<TraceImage> images(count);
  for (auto& image : images) {
    image.values = cv::Mat::zeros(patch.size(), CV_32F);
    image.share = cv::Mat::zeros(patch.size(), CV_32F);
    image.window = window;
    image.origin = patch.tl();
  }
  std::vector<cv::Mat> templates(count);
  std::vector<Trace> out(count);
  for (int round = 0; round < 3; ++round) {
    for (std::size_t k = 0; k < count; ++k) {
      templates[k] = symmetric_template(light, window, centre[k]);
    }
    for (int y = 0; y < patch.height; ++y) {
      for (int x = 0; x < patch.width; ++x) {
        if (!window.at<uchar>(y, x)) continue;
        const double value = light.at<float>(y, x);
        double total = 0;
        std::size_t nearest = 0;
        double nearest_d2 = 1e300;
        for (std::size_t k = 0; k < count; ++k) {
          total += templates[k].at<float>(y, x);
          const double d2 =
              (x - centre[k].x) * (x - centre[k].x) + (y - centre[k].y) * (y - centre[k].y);
          if (d2 < nearest_d2) {
            nearest_d2 = d2;
            nearest = k;
          }
        }
        for (std::size_t k = 0; k < count; ++k) {
          const double share =
              total > 0 ? templates[k].at<float>(y, x) / total : (k == nearest ? 1.0 : 0.0);
          images[k].share.at<float>(y, x) = static_cast<float>(share);
          images[k].values.at<float>(y, x) = static_cast<float>(share * value);
        }
      }
    }
    for (std::size_t k = 0; k < count; ++k) {
      out[k] = measure_single(planes, images[k], summaries[k], regions[k], margin_px);
      out[k].blended = true;
      centre[k] = {out[k].u - patch.x, out[k].v - patch.y};
    }
  }
  return out;
}

}  // namespace facetlab::vision::detail
