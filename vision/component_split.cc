#include "vision/component_split.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "vision/segmentation.h"

namespace facetlab::vision::detail {
namespace {

struct Region {
  int parent = 0;
  double peak = 0;
  cv::Point peak_pixel;
};

int find_root(std::vector<Region>& regions, int r) {
  while (regions[static_cast<std::size_t>(r)].parent != r) {
    auto& node = regions[static_cast<std::size_t>(r)];
    node.parent = regions[static_cast<std::size_t>(node.parent)].parent;
    r = node.parent;
  }
  return r;
}

}  // namespace

// Pixels of one component, split into traces. Pixels are visited from bright to faint; a
// pixel touching two regions is a saddle, and the fainter region survives as its own
// trace only if its peak stands significantly above the saddle (else it is noise on the
// other's flank, or a dent in a flat top, and merges).
// *saddle_fraction gets, per trace, its highest saddle with another trace over its peak
// (0 when alone): how much the traces overlap.
std::vector<std::vector<cv::Point>> split_component(const Planes& planes,
                                                    const std::vector<cv::Point>& pixels,
                                                    cv::Rect box, const DetectOptions& options,
                                                    std::vector<double>* saddle_fraction) {
  // The flooding runs on a lightly smoothed copy: it keeps most of the dip between two
  // touching spots while cutting the pixel noise (0.7 px maximises dip / noise for spots
  // of sigma 1.5-2 px 2.5 sigma apart: 3.6 against 2.8 unsmoothed at peak SNR 100).
  const int margin = 3;
  const cv::Rect outer = (box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
                         cv::Rect(cv::Point(0, 0), planes.residual->size());
  int kernel_size = 0;
  const double sigma_factor =
      smoothing_noise_factor(options.split_smoothing_sigma_px, &kernel_size);
  const double variance_factor = sigma_factor * sigma_factor;
  cv::Mat smooth;
  cv::GaussianBlur((*planes.residual)(outer), smooth, cv::Size(kernel_size, kernel_size),
                   options.split_smoothing_sigma_px, options.split_smoothing_sigma_px,
                   cv::BORDER_REPLICATE);
  std::vector<std::size_t> order(pixels.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto value = [&](const cv::Point& p) { return smooth.at<float>(p.y - outer.y, p.x - outer.x); };
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return value(pixels[a]) > value(pixels[b]); });
  cv::Mat owner(box.size(), CV_32S, cv::Scalar(-1));
  std::vector<Region> regions;
  struct Saddle {
    int a, b;
    double value;
  };
  std::vector<Saddle> saddles;
  std::vector<int> pixel_region(pixels.size(), -1);
  for (std::size_t k : order) {
    const cv::Point p = pixels[k];
    const double x = value(p);
    int roots[8];
    int root_count = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const cv::Point q(p.x - box.x + dx, p.y - box.y + dy);
        if (q.x < 0 || q.y < 0 || q.x >= box.width || q.y >= box.height) continue;
        const int o = owner.at<int>(q);
        if (o < 0) continue;
        const int root = find_root(regions, o);
        if (std::find(roots, roots + root_count, root) == roots + root_count) {
          roots[root_count++] = root;
        }
      }
    }
    int mine = 0;
    if (root_count == 0) {
      mine = static_cast<int>(regions.size());
      regions.push_back({mine, x, p});
    } else {
      mine = roots[0];
      for (int i = 1; i < root_count; ++i) {
        if (regions[static_cast<std::size_t>(roots[i])].peak >
            regions[static_cast<std::size_t>(mine)].peak) {
          mine = roots[i];
        }
      }
      for (int i = 0; i < root_count; ++i) {
        const int other = roots[i];
        if (other == mine) continue;
        const Region& o = regions[static_cast<std::size_t>(other)];
        const double dip = o.peak - x;
        const double noise = std::sqrt(
            variance_factor * (variance_at(planes, o.peak_pixel.x, o.peak_pixel.y, o.peak) +
                               variance_at(planes, p.x, p.y, x)));
        const bool significant =
            dip > options.split_sigma * noise && dip > options.split_fraction * o.peak;
        if (!significant) {
          regions[static_cast<std::size_t>(other)].parent = mine;
        } else {
          saddles.push_back({mine, other, x});
        }
      }
    }
    owner.at<int>(p.y - box.y, p.x - box.x) = mine;
    pixel_region[k] = mine;
  }
  std::vector<int> slot(regions.size(), -1);
  std::vector<std::vector<cv::Point>> out;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    const auto root = static_cast<std::size_t>(find_root(regions, pixel_region[k]));
    if (slot[root] < 0) {
      slot[root] = static_cast<int>(out.size());
      out.emplace_back();
    }
    out[static_cast<std::size_t>(slot[root])].push_back(pixels[k]);
  }
  saddle_fraction->assign(out.size(), 0.0);
  for (const Saddle& saddle : saddles) {
    const int a = find_root(regions, saddle.a), b = find_root(regions, saddle.b);
    if (a == b) continue;
    for (int r : {a, b}) {
      const auto k = static_cast<std::size_t>(slot[static_cast<std::size_t>(r)]);
      const double peak = regions[static_cast<std::size_t>(r)].peak;
      if (peak > 0) (*saddle_fraction)[k] = std::max((*saddle_fraction)[k], saddle.value / peak);
    }
  }
  return out;
}

}  // namespace facetlab::vision::detail
