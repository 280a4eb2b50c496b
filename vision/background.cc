#include "vision/background.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "util/error.h"
#include "util/math.h"

namespace facetlab::vision {
namespace {

double full_scale_for_depth(int depth) {
  return depth == CV_8U ? 255.0 : 65535.0;
}

void validate_linearisation(const Linearisation& linearisation, std::size_t codes,
                            const std::string& source) {
  if (!(linearisation.gamma > 0.0) || !std::isfinite(linearisation.gamma)) {
    throw InputError(located(source, "gamma", "must be a finite number > 0"));
  }
  if (!(linearisation.saturation_code >= 0.0) || !std::isfinite(linearisation.saturation_code)) {
    throw InputError(located(source, "saturation code", "must be a finite number >= 0"));
  }
  const auto& curve = linearisation.response_curve;
  if (curve.empty()) return;
  if (curve.size() != codes) {
    throw InputError(located(source, "response curve",
                             "has " + std::to_string(curve.size()) + " entries, the image needs " +
                                 std::to_string(codes)));
  }
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (!std::isfinite(curve[i]) || (i > 0 && curve[i] < curve[i - 1])) {
      throw InputError(located(source, "response curve entry " + std::to_string(i),
                               "must be finite and not below the previous entry"));
    }
  }
}

// Variance of a unit Gaussian truncated at +-c, for un-biasing a clipped standard
// deviation: 1 - 2 c phi(c) / (2 Phi(c) - 1).
double truncated_variance(double c) {
  const double phi = std::exp(-0.5 * c * c) / std::sqrt(2.0 * kPi);
  const double mass = std::erf(c / std::sqrt(2.0));
  return mass > 0 ? 1.0 - 2.0 * c * phi / mass : 1.0;
}

struct CellStatistics {
  bool valid = false;
  double level = 0;
  double noise = 0;
};

// Sigma clipping: first around the median with a MAD scale (robust to a trace taking up
// to half the cell), then around the clipped mean with the clipped standard deviation
// (linear passes only, no more sorting). The level is the clipped mean and the noise the
// clipped standard deviation corrected for the truncation (a median of integer codes
// would be off by up to half a code; a MAD of them is quantised).
CellStatistics clipped_statistics(std::vector<float>& samples, const BackgroundOptions& options) {
  CellStatistics out;
  if (samples.size() < 4) return out;
  // The robust start (median, MAD) from at most 256 evenly spread samples: it only has to
  // put the first clip in the right place, the clipped passes below use every sample, and
  // the two selections of all 1024 samples were most of the background's cost.
  const std::size_t step = std::max<std::size_t>(1, samples.size() / 256);
  std::vector<float> start;
  start.reserve(samples.size() / step + 1);
  for (std::size_t i = 0; i < samples.size(); i += step) start.push_back(samples[i]);
  double centre = upper_median_in_place(start);
  for (float& x : start) x = static_cast<float>(std::fabs(x - centre));
  double scale = 1.4826 * upper_median_in_place(start);
  const double truncation = std::sqrt(truncated_variance(options.clip_sigma));
  double mean = centre, std_dev = 0;
  for (int iteration = 0; iteration < std::max(1, options.clip_iterations); ++iteration) {
    // A MAD of zero (more than half the samples one code) falls back to no clipping.
    const double limit = scale > 0 ? options.clip_sigma * scale : 1e300;
    double n = 0, sum = 0, sum2 = 0;
    for (float x : samples) {
      const double d = x - centre;
      if (std::fabs(d) > limit) continue;
      n += 1;
      sum += d;
      sum2 += d * d;
    }
    if (n < 4) return out;
    mean = centre + sum / n;
    std_dev = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)) * n / (n - 1));
    centre = mean;
    scale = scale > 0 ? std_dev / truncation : 0.0;
  }
  out.valid = true;
  out.level = mean;
  out.noise = scale > 0 ? std_dev / truncation : std_dev;
  return out;
}

// Fills invalid cells with the mean of valid neighbours, growing outwards, so that a
// masked region (the laser hole) takes the level around it.
void fill_invalid_cells(cv::Mat& grid, cv::Mat& valid) {
  for (int pass = 0; pass < grid.rows + grid.cols; ++pass) {
    bool any_invalid = false;
    cv::Mat next_valid = valid.clone();
    for (int r = 0; r < grid.rows; ++r) {
      for (int c = 0; c < grid.cols; ++c) {
        if (valid.at<uchar>(r, c)) continue;
        double sum = 0;
        int count = 0;
        for (int dr = -1; dr <= 1; ++dr) {
          for (int dc = -1; dc <= 1; ++dc) {
            const int rr = r + dr, cc = c + dc;
            if (rr < 0 || cc < 0 || rr >= grid.rows || cc >= grid.cols) continue;
            if (!valid.at<uchar>(rr, cc)) continue;
            sum += grid.at<float>(rr, cc);
            ++count;
          }
        }
        if (count > 0) {
          grid.at<float>(r, c) = static_cast<float>(sum / count);
          next_valid.at<uchar>(r, c) = 1;
        } else {
          any_invalid = true;
        }
      }
    }
    valid = next_valid;
    if (!any_invalid) return;
  }
}

// Cell centres along one axis in pixel coordinates; the last cell may be partial.
std::vector<double> cell_centres(int length, int cell) {
  std::vector<double> centres;
  for (int start = 0; start < length; start += cell) {
    const int end = std::min(length, start + cell);
    centres.push_back(0.5 * (start + end) - 0.5);
  }
  return centres;
}

// Per pixel along one axis: the lower of the two cell centres it is interpolated between
// and the weight of the upper one. Beyond the outer centres the nearest two cells
// extrapolate linearly (half a cell at most), so a gradient reaches the image border.
void axis_weights(int length, int cell, std::vector<int>& index, std::vector<float>& fraction) {
  const std::vector<double> centres = cell_centres(length, cell);
  index.assign(static_cast<std::size_t>(length), 0);
  fraction.assign(static_cast<std::size_t>(length), 0.0f);
  if (centres.size() < 2) return;
  const std::size_t last = centres.size() - 2;
  std::size_t i = 0;
  for (int x = 0; x < length; ++x) {
    while (i < last && centres[i + 1] <= x) ++i;
    const auto k = static_cast<std::size_t>(x);
    index[k] = static_cast<int>(i);
    fraction[k] = static_cast<float>((x - centres[i]) / (centres[i + 1] - centres[i]));
  }
}

// One image row of a grid's bilinear interpolation.
void grid_row(const Background& background, const cv::Mat& grid, int y, float* out) {
  const auto ky = static_cast<std::size_t>(y);
  const int r0 = background.row_cell[ky];
  const int r1 = std::min(grid.rows - 1, r0 + 1);
  const float t = background.row_weight[ky];
  const float* g0 = grid.ptr<float>(r0);
  const float* g1 = grid.ptr<float>(r1);
  // The row of cell values first (a few dozen), then the columns.
  float cells[4096];
  std::vector<float> many;
  float* row = cells;
  if (grid.cols > 4096) {
    many.resize(static_cast<std::size_t>(grid.cols));
    row = many.data();
  }
  for (int c = 0; c < grid.cols; ++c) row[c] = (1 - t) * g0[c] + t * g1[c];
  const int last_col = grid.cols - 1;
  const int width = background.image_size.width;
  for (int x = 0; x < width; ++x) {
    const auto kx = static_cast<std::size_t>(x);
    const int c0 = background.column_cell[kx];
    const int c1 = std::min(last_col, c0 + 1);
    const float s = background.column_weight[kx];
    out[x] = (1 - s) * row[c0] + s * row[c1];
  }
}

float grid_at(const Background& background, const cv::Mat& grid, int x, int y) {
  const auto kx = static_cast<std::size_t>(x), ky = static_cast<std::size_t>(y);
  const int r0 = background.row_cell[ky], c0 = background.column_cell[kx];
  const int r1 = std::min(grid.rows - 1, r0 + 1), c1 = std::min(grid.cols - 1, c0 + 1);
  const float t = background.row_weight[ky], s = background.column_weight[kx];
  const float top = (1 - s) * grid.at<float>(r0, c0) + s * grid.at<float>(r0, c1);
  const float bottom = (1 - s) * grid.at<float>(r1, c0) + s * grid.at<float>(r1, c1);
  return (1 - t) * top + t * bottom;
}

cv::Mat grid_map(const Background& background, const cv::Mat& grid) {
  cv::Mat out(background.image_size, CV_32F);
  for (int y = 0; y < out.rows; ++y) grid_row(background, grid, y, out.ptr<float>(y));
  return out;
}

}  // namespace

double grid_median(const cv::Mat& grid) {
  std::vector<float> values(grid.begin<float>(), grid.end<float>());
  if (values.empty()) return 0;
  return upper_median_in_place(values);
}

double linear_from_code(double code, double full_scale_code, const Linearisation& linearisation) {
  if (!linearisation.response_curve.empty()) {
    const auto& curve = linearisation.response_curve;
    const double clamped = std::clamp(code, 0.0, static_cast<double>(curve.size() - 1));
    const auto low = static_cast<std::size_t>(std::floor(clamped));
    const std::size_t high = std::min(curve.size() - 1, low + 1);
    const double t = clamped - static_cast<double>(low);
    return (1 - t) * curve[low] + t * curve[high];
  }
  if (linearisation.gamma == 1.0) return code;
  return full_scale_code * std::pow(std::max(0.0, code) / full_scale_code, linearisation.gamma);
}

double code_from_linear(double linear, double full_scale_code, const Linearisation& linearisation) {
  if (!linearisation.response_curve.empty()) {
    const auto& curve = linearisation.response_curve;
    const auto upper = std::lower_bound(curve.begin(), curve.end(), linear);
    if (upper == curve.begin()) return 0;
    if (upper == curve.end()) return static_cast<double>(curve.size() - 1);
    const double hi = *upper, lo = *(upper - 1);
    const double base = static_cast<double>(upper - curve.begin() - 1);
    return hi > lo ? base + (linear - lo) / (hi - lo) : base;
  }
  if (linearisation.gamma == 1.0) return linear;
  return full_scale_code *
         std::pow(std::max(0.0, linear) / full_scale_code, 1.0 / linearisation.gamma);
}

LinearImage linearise(const cv::Mat& image, const Linearisation& linearisation,
                      const std::string& source) {
  if (image.empty()) throw InputError(located(source, "", "the image is empty"));
  const int depth = image.depth();
  if (depth != CV_8U && depth != CV_16U) {
    throw InputError(located(source, "", "only 8- and 16-bit images are supported"));
  }
  const int channels = image.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    throw InputError(located(source, "", "expected 1, 3 or 4 channels"));
  }
  const double full_scale = full_scale_for_depth(depth);
  const std::size_t codes = depth == CV_8U ? 256 : 65536;
  validate_linearisation(linearisation, codes, source);
  const double saturation_code = linearisation.saturation_code > 0
                                     ? std::min(full_scale, linearisation.saturation_code)
                                     : full_scale;
  std::vector<float> table(codes);
  for (std::size_t code = 0; code < codes; ++code) {
    table[code] =
        static_cast<float>(linear_from_code(static_cast<double>(code), full_scale, linearisation));
  }
  const double saturated_from = kSaturationFraction * saturation_code;
  LinearImage out;
  out.bit_depth = depth == CV_8U ? 8 : 16;
  out.code_values = table;
  out.saturation_level = linear_from_code(saturation_code, full_scale, linearisation);
  out.values.create(image.rows, image.cols, CV_32F);
  if (channels == 1) {
    // The common case, vectorised by OpenCV: a linear raw photo converts directly.
    if (linearisation.gamma == 1.0 && linearisation.response_curve.empty()) {
      image.convertTo(out.values, CV_32F);
    } else {
      for (int y = 0; y < image.rows; ++y) {
        float* dst = out.values.ptr<float>(y);
        if (depth == CV_8U) {
          const uchar* src = image.ptr<uchar>(y);
          for (int x = 0; x < image.cols; ++x) dst[x] = table[src[x]];
        } else {
          const ushort* src = image.ptr<ushort>(y);
          for (int x = 0; x < image.cols; ++x) dst[x] = table[src[x]];
        }
      }
    }
    // Codes are integers: code >= saturated_from <=> code > ceil(saturated_from) - 1.
    cv::compare(image, std::ceil(saturated_from) - 0.5, out.saturated, cv::CMP_GT);
    return out;
  }
  // Only the colour channels (B, G, R) carry light; a fourth is alpha.
  const int colour = std::min(channels, 3);
  out.saturated = cv::Mat::zeros(image.rows, image.cols, CV_8U);
  for (int y = 0; y < image.rows; ++y) {
    float* dst = out.values.ptr<float>(y);
    uchar* sat = out.saturated.ptr<uchar>(y);
    for (int x = 0; x < image.cols; ++x) {
      double sum = 0;
      bool clipped = false;
      for (int c = 0; c < colour; ++c) {
        const int code = depth == CV_8U ? image.ptr<uchar>(y)[x * channels + c]
                                        : image.ptr<ushort>(y)[x * channels + c];
        sum += table[static_cast<std::size_t>(code)];
        clipped = clipped || code >= saturated_from;
      }
      dst[x] = static_cast<float>(sum / colour);
      sat[x] = clipped ? 255 : 0;
    }
  }
  return out;
}

double quantisation_variance(const LinearImage& image, double level) {
  const std::vector<float>& codes = image.code_values;
  if (codes.size() < 2) return 1.0 / 12.0;
  // The first code above the level and the one below it.
  const auto upper = std::upper_bound(codes.begin(), codes.end(), static_cast<float>(level));
  const std::size_t high = std::clamp<std::size_t>(upper - codes.begin(), 1, codes.size() - 1);
  const double step = codes[high] - codes[high - 1];
  return step * step / 12.0;
}

Background estimate_background(const cv::Mat& values, const cv::Mat& excluded,
                               const BackgroundOptions& options) {
  CV_Assert(values.type() == CV_32F);
  CV_Assert(excluded.empty() || (excluded.type() == CV_8U && excluded.size() == values.size()));
  const int cell = std::max(8, options.cell_px);
  const int cols = (values.cols + cell - 1) / cell;
  const int rows = (values.rows + cell - 1) / cell;
  cv::Mat level_grid = cv::Mat::zeros(rows, cols, CV_32F);
  cv::Mat noise_grid = cv::Mat::zeros(rows, cols, CV_32F);
  cv::Mat valid = cv::Mat::zeros(rows, cols, CV_8U);
  std::vector<float> samples;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int x0 = c * cell, y0 = r * cell;
      const int x1 = std::min(values.cols, x0 + cell), y1 = std::min(values.rows, y0 + cell);
      const double area = static_cast<double>(x1 - x0) * (y1 - y0);
      const int stride =
          std::max(1, static_cast<int>(
                          std::ceil(std::sqrt(area / std::max(16, options.max_samples_per_cell)))));
      samples.clear();
      int offered = 0;
      for (int y = y0; y < y1; y += stride) {
        const float* row = values.ptr<float>(y);
        const uchar* skip = excluded.empty() ? nullptr : excluded.ptr<uchar>(y);
        for (int x = x0; x < x1; x += stride) {
          ++offered;
          if (skip && skip[x]) continue;
          samples.push_back(row[x]);
        }
      }
      if (samples.size() < options.min_valid_fraction * offered) continue;
      const CellStatistics stats = clipped_statistics(samples, options);
      if (!stats.valid) continue;
      level_grid.at<float>(r, c) = static_cast<float>(stats.level);
      noise_grid.at<float>(r, c) = static_cast<float>(std::max(options.noise_floor, stats.noise));
      valid.at<uchar>(r, c) = 1;
    }
  }
  if (cv::countNonZero(valid) == 0) {
    level_grid.setTo(0);
    noise_grid.setTo(options.noise_floor);
  } else {
    cv::Mat noise_valid = valid.clone();
    fill_invalid_cells(level_grid, valid);
    fill_invalid_cells(noise_grid, noise_valid);
  }
  // A cell a large trace dominates stands out from its neighbours; only such outliers
  // take the neighbourhood median (filtering every cell would bend the corners of a
  // gradient, where all neighbours lie on one side).
  if (rows >= 3 && cols >= 3) {
    cv::Mat level_median, noise_median;  // separate buffers: the grids must not alias
    cv::medianBlur(level_grid, level_median, 3);
    cv::medianBlur(noise_grid, noise_median, 3);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const float tolerance = 0.5f * noise_median.at<float>(r, c);
        if (std::fabs(level_grid.at<float>(r, c) - level_median.at<float>(r, c)) > tolerance ||
            noise_grid.at<float>(r, c) > 1.5f * noise_median.at<float>(r, c)) {
          level_grid.at<float>(r, c) = level_median.at<float>(r, c);
          noise_grid.at<float>(r, c) = noise_median.at<float>(r, c);
        }
      }
    }
  }
  Background out;
  out.level_grid = level_grid;
  out.noise_grid = noise_grid;
  out.cell_px = cell;
  out.image_size = values.size();
  axis_weights(values.cols, cell, out.column_cell, out.column_weight);
  axis_weights(values.rows, cell, out.row_cell, out.row_weight);
  out.median_level = grid_median(level_grid);
  out.median_noise = grid_median(noise_grid);
  return out;
}

float level_at(const Background& background, int x, int y) {
  return grid_at(background, background.level_grid, x, y);
}
float noise_at(const Background& background, int x, int y) {
  return grid_at(background, background.noise_grid, x, y);
}
void level_row(const Background& background, int y, float* out) {
  grid_row(background, background.level_grid, y, out);
}
void noise_row(const Background& background, int y, float* out) {
  grid_row(background, background.noise_grid, y, out);
}
cv::Mat level_map(const Background& background) {
  return grid_map(background, background.level_grid);
}
cv::Mat noise_map(const Background& background) {
  return grid_map(background, background.noise_grid);
}

}  // namespace facetlab::vision
