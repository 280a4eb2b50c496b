#include "tools/report_background.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "util/math.h"

namespace facetlab::cli {
namespace {

constexpr int kLargestSidePx = 1200;

cv::Mat gray_float(const cv::Mat& image) {
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  cv::Mat out;
  gray.convertTo(out, CV_32F);
  return out;
}

// Median and median absolute deviation of up to ~100 000 pixels, evenly sampled.
std::pair<double, double> median_and_mad(const cv::Mat& image) {
  const size_t total = image.total();
  const size_t stride = std::max<size_t>(1, total / 100000);
  std::vector<double> values;
  for (size_t i = 0; i < total; i += stride) values.push_back(image.at<float>(static_cast<int>(i)));
  const double middle = median(values);
  for (double& v : values) v = std::abs(v - middle);
  return {middle, median(values)};
}

}  // namespace

std::string base64_encoded(const std::string& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    unsigned value = 0;
    for (size_t k = 0; k < 3; ++k) {
      value = (value << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (size_t k = 0; k < 4; ++k) {
      out += k <= n ? kAlphabet[(value >> (18 - 6 * k)) & 0x3F] : '=';
    }
  }
  return out;
}

std::string report_background_uri(const std::string& photo_bytes) {
  const std::vector<uchar> encoded(photo_bytes.begin(), photo_bytes.end());
  const cv::Mat image = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
  if (image.empty()) return "";
  cv::Mat pixels = gray_float(image);
  cv::Mat mono = pixels.reshape(1, 1);
  const auto [background, mad] = median_and_mad(mono);
  const double noise = 1.4826 * mad;  // the MAD of Gaussian noise is 0.674 sigma
  const double softening = std::max(3.0 * noise, 1e-6);
  // Noise within 2 sigma of the background stays white, so the traces stand out.
  const double floor = background + 2.0 * noise;
  double top = 0.0;
  cv::minMaxLoc(pixels, nullptr, &top);
  const double scale = 255.0 / std::asinh(std::max(top - floor, softening) / softening);
  cv::Mat negative(pixels.size(), CV_8U);
  for (int y = 0; y < pixels.rows; ++y) {
    const float* in = pixels.ptr<float>(y);
    uchar* out = negative.ptr<uchar>(y);
    for (int x = 0; x < pixels.cols; ++x) {
      const double lifted = std::max(0.0, static_cast<double>(in[x]) - floor) / softening;
      out[x] = cv::saturate_cast<uchar>(255.0 - scale * std::asinh(lifted));
    }
  }
  const int largest = std::max(negative.cols, negative.rows);
  if (largest > kLargestSidePx) {
    const double factor = static_cast<double>(kLargestSidePx) / largest;
    cv::resize(negative, negative, cv::Size(), factor, factor, cv::INTER_AREA);
  }
  std::vector<uchar> png;
  cv::imencode(".png", negative, png);
  return "data:image/png;base64," + base64_encoded(std::string(png.begin(), png.end()));
}

}  // namespace facetlab::cli
