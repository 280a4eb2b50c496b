#include "vision/segmentation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace facetlab::vision::detail {

// Empty when nothing is ignored (no mask, no hole): a 12-Mpx plane of zeros costs more
// to allocate than everything it would be read for.
cv::Mat ignored_pixels(cv::Size size, const DetectOptions& options) {
  const bool hole = options.hole && options.hole->radius_px > 0;
  if (options.mask.empty() && !hole) return {};
  cv::Mat ignored = cv::Mat::zeros(size, CV_8U);
  if (!options.mask.empty()) {
    CV_Assert(options.mask.type() == CV_8U && options.mask.size() == size);
    ignored.setTo(255, options.mask);
  }
  if (hole) {
    cv::circle(ignored, cv::Point(cvRound(options.hole->u * 16), cvRound(options.hole->v * 16)),
               cvRound(options.hole->radius_px * 16), cv::Scalar(255), cv::FILLED, cv::LINE_8, 4);
  }
  return ignored;
}

// Flags before detection: near saturation (a 3x3 dilation of the saturated pixels) and
// ignored.
cv::Mat initial_flags(const cv::Mat& saturated, const cv::Mat& ignored) {
  cv::Mat flags;
  cv::dilate(saturated, flags, cv::Mat::ones(3, 3, CV_8U));
  for (int y = 0; y < flags.rows; ++y) {
    uchar* f = flags.ptr<uchar>(y);
    const uchar* ign = ignored.empty() ? nullptr : ignored.ptr<uchar>(y);
    for (int x = 0; x < flags.cols; ++x) {
      f[x] = static_cast<uchar>((f[x] ? kNearSaturation : 0) | (ign && ign[x] ? kIgnored : 0));
    }
  }
  return flags;
}

// 2D Gaussian kernel's noise gain: a filtered white-noise pixel has sigma x this factor.
double smoothing_noise_factor(double sigma_px, int* kernel_size) {
  *kernel_size =
      2 * static_cast<int>(std::ceil(2.0 * sigma_px)) + 1;  // +-2 sigma: 95 % of the weight
  const cv::Mat kernel = cv::getGaussianKernel(*kernel_size, sigma_px, CV_64F);
  return kernel.dot(kernel);  // (sqrt(sum g^2))^2 for the separable product
}

// residual = values - background level, one row at a time (the level is never stored);
// `residual` may be `values` itself.
void subtract_background(const cv::Mat& values, const Background& background, cv::Mat& residual) {
  std::vector<float> level(static_cast<std::size_t>(values.cols));
  for (int y = 0; y < values.rows; ++y) {
    level_row(background, y, level.data());
    const float* v = values.ptr<float>(y);
    float* r = residual.ptr<float>(y);
    for (int x = 0; x < values.cols; ++x) r[x] = v[x] - level[static_cast<std::size_t>(x)];
  }
}

// The matched filter (a Gaussian of sigma_px) in strips of rows, each compared at once
// with its noise: sets `grow_bit` where the filtered value exceeds grow_level x (filtered
// noise) and `seed_bit` above seed_level x (filtered noise); saturated pixels get both;
// ignored pixels neither. The filtered image is never stored whole. Zero beyond the
// border: a replicated border pixel would enter the sum several times and make the
// filtered noise there larger than the noise factor says (false detections along the
// edges); inside the image a strip's filter reads the rows around it (an OpenCV ROI
// without BORDER_ISOLATED), so strips join seamlessly.
void threshold_filtered(const cv::Mat& residual, const Background& background,
                        const cv::Mat& saturated, double sigma_px, double seed_level,
                        double grow_level, uchar seed_bit, uchar grow_bit, cv::Mat& flags,
                        std::vector<cv::Point>* seeds) {
  int size = 0;
  const double noise_factor = smoothing_noise_factor(sigma_px, &size);
  const int strip_rows = 64;
  cv::Mat smooth;
  std::vector<float> noise(static_cast<std::size_t>(residual.cols));
  const auto seed_factor = static_cast<float>(seed_level * noise_factor);
  const auto grow_factor = static_cast<float>(grow_level * noise_factor);
  for (int y0 = 0; y0 < residual.rows; y0 += strip_rows) {
    const int y1 = std::min(residual.rows, y0 + strip_rows);
    cv::GaussianBlur(residual.rowRange(y0, y1), smooth, cv::Size(size, size), sigma_px, sigma_px,
                     cv::BORDER_CONSTANT);
    for (int y = y0; y < y1; ++y) {
      noise_row(background, y, noise.data());
      const float* s = smooth.ptr<float>(y - y0);
      const uchar* sat = saturated.ptr<uchar>(y);
      uchar* f = flags.ptr<uchar>(y);
      for (int x = 0; x < residual.cols; ++x) {
        const float n = noise[static_cast<std::size_t>(x)];
        uchar bits = 0;
        if (sat[x] || s[x] > seed_factor * n) {
          bits = seed_bit | grow_bit;
        } else if (s[x] > grow_factor * n) {
          bits = grow_bit;
        }
        if (f[x] & kIgnored) bits = 0;
        f[x] |= bits;
        if ((bits & seed_bit) && seeds) seeds->emplace_back(x, y);
      }
    }
  }
}

// Hysteresis: components grow (8-connected) from the seed pixels through kGrow pixels.
// Only pixels of traces are visited after the one scan for seeds (labelling every noise
// blob of a 12-Mpx photo costs more than the rest together).
std::vector<Component> grow_components(const std::vector<cv::Point>& seeds, cv::Mat& flags) {
  std::vector<Component> out;
  std::vector<cv::Point> queue;
  for (const cv::Point& seed : seeds) {
    if (flags.at<uchar>(seed) & kMember) continue;
    Component component;
    queue.assign(1, seed);
    flags.at<uchar>(seed) |= kMember;
    int x0 = seed.x, x1 = seed.x, y0 = seed.y, y1 = seed.y;
    while (!queue.empty()) {
      const cv::Point p = queue.back();
      queue.pop_back();
      component.pixels.push_back(p);
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y);
      y1 = std::max(y1, p.y);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = p.x + dx, y = p.y + dy;
          if (x < 0 || y < 0 || x >= flags.cols || y >= flags.rows) continue;
          uchar& f = flags.at<uchar>(y, x);
          if ((f & kMember) || !(f & kGrow)) continue;
          f |= kMember;
          queue.emplace_back(x, y);
        }
      }
    }
    component.box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    component.own = cv::Mat::zeros(component.box.size(), CV_8U);
    for (const auto& p : component.pixels) component.own.at<uchar>(p - component.box.tl()) = 1;
    out.push_back(std::move(component));
  }
  return out;
}

}  // namespace facetlab::vision::detail
