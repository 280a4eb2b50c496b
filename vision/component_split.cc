#include "vision/component_split.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "util/union_find.h"
#include "vision/segmentation.h"

namespace facetlab::vision::detail {
namespace {

// A region's brightest pixel: the one it started from.
struct Peak {
  double value = 0;
  cv::Point pixel;
};

// Two regions that met at a pixel of `value` without merging.
struct Saddle {
  int a, b;
  double value;
};

// The flood's result: the regions as disjoint sets (a region merged into a brighter one
// is attached to it), each region's peak (indexed like the sets), the saddles, and the
// region each pixel joined.
struct Flood {
  UnionFind regions;
  std::vector<Peak> peaks;
  std::vector<Saddle> saddles;
  std::vector<int> pixel_region;
};

// The residual in `box` grown by a margin and clipped to the image, smoothed by a Gaussian
// of sigma_px: it keeps most of the dip between two touching spots while cutting the pixel
// noise (0.7 px maximises dip / noise for spots of sigma 1.5-2 px 2.5 sigma apart: 3.6
// against 2.8 unsmoothed at peak SNR 100). *outer gets the patch's rectangle.
cv::Mat smoothed_patch(const cv::Mat& residual, cv::Rect box, double sigma_px, cv::Rect* outer) {
  const int margin = 3;
  *outer = (box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
           cv::Rect(cv::Point(0, 0), residual.size());
  int kernel_size = 0;
  smoothing_noise_factor(sigma_px, &kernel_size);
  cv::Mat smooth;
  cv::GaussianBlur(residual(*outer), smooth, cv::Size(kernel_size, kernel_size), sigma_px, sigma_px,
                   cv::BORDER_REPLICATE);
  return smooth;
}

// The distinct roots of the regions that own the 8 neighbours of p (`owner` covers `box`);
// returns their count.
int neighbour_roots(const cv::Mat& owner, cv::Point p, cv::Rect box, UnionFind& regions,
                    int roots[8]) {
  int root_count = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const cv::Point q(p.x - box.x + dx, p.y - box.y + dy);
      if (q.x < 0 || q.y < 0 || q.x >= box.width || q.y >= box.height) continue;
      const int o = owner.at<int>(q);
      if (o < 0) continue;
      const int root = regions.find(o);
      if (std::find(roots, roots + root_count, root) == roots + root_count) {
        roots[root_count++] = root;
      }
    }
  }
  return root_count;
}

// Pixels are visited from bright to faint (by `value`, the smoothed residual). A pixel
// touching no region starts one; a pixel touching several joins the brightest, and each
// fainter one survives as its own region only if its peak stands significantly above this
// saddle (else it is noise on the other's flank, or a dent in a flat top, and merges).
template <typename Value>
Flood flood(const Planes& planes, const std::vector<cv::Point>& pixels, cv::Rect box,
            const DetectOptions& options, Value value) {
  int kernel_size = 0;
  const double sigma_factor =
      smoothing_noise_factor(options.split_smoothing_sigma_px, &kernel_size);
  const double variance_factor = sigma_factor * sigma_factor;
  std::vector<std::size_t> order(pixels.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return value(pixels[a]) > value(pixels[b]); });
  cv::Mat owner(box.size(), CV_32S, cv::Scalar(-1));
  Flood out;
  out.pixel_region.assign(pixels.size(), -1);
  auto peak = [&](int region) -> const Peak& {
    return out.peaks[static_cast<std::size_t>(region)];
  };
  for (std::size_t k : order) {
    const cv::Point p = pixels[k];
    const double x = value(p);
    int roots[8];
    const int root_count = neighbour_roots(owner, p, box, out.regions, roots);
    int mine = 0;
    if (root_count == 0) {
      mine = out.regions.add();
      out.peaks.push_back({x, p});
    } else {
      mine = roots[0];
      for (int i = 1; i < root_count; ++i) {
        if (peak(roots[i]).value > peak(mine).value) mine = roots[i];
      }
      for (int i = 0; i < root_count; ++i) {
        const int other = roots[i];
        if (other == mine) continue;
        const Peak& o = peak(other);
        const double dip = o.value - x;
        const double noise =
            std::sqrt(variance_factor * (variance_at(planes, o.pixel.x, o.pixel.y, o.value) +
                                         variance_at(planes, p.x, p.y, x)));
        // A saturated pixel that joins two saturated regions joins one plateau: what looks
        // like a dip there is the smoothing of a thin part of a clipped flat top (a sharp
        // sliver), not light between two traces.
        const bool one_plateau =
            planes.saturated->at<uchar>(p) != 0 && planes.saturated->at<uchar>(o.pixel) != 0;
        const bool significant = !one_plateau && dip > options.split_sigma * noise &&
                                 dip > options.split_fraction * o.value;
        if (!significant) {
          out.regions.attach(other, mine);
        } else {
          out.saddles.push_back({mine, other, x});
        }
      }
    }
    owner.at<int>(p.y - box.y, p.x - box.x) = mine;
    out.pixel_region[k] = mine;
  }
  return out;
}

}  // namespace

std::vector<std::vector<cv::Point>> split_component(const Planes& planes,
                                                    const std::vector<cv::Point>& pixels,
                                                    cv::Rect box, const DetectOptions& options,
                                                    std::vector<double>* saddle_fraction) {
  cv::Rect outer;
  const cv::Mat smooth =
      smoothed_patch(*planes.residual, box, options.split_smoothing_sigma_px, &outer);
  auto value = [&](const cv::Point& p) { return smooth.at<float>(p.y - outer.y, p.x - outer.x); };
  Flood f = flood(planes, pixels, box, options, value);
  // One trace per surviving region, in the order of the pixels.
  std::vector<int> slot(static_cast<std::size_t>(f.regions.size()), -1);
  std::vector<std::vector<cv::Point>> out;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    const auto root = static_cast<std::size_t>(f.regions.find(f.pixel_region[k]));
    if (slot[root] < 0) {
      slot[root] = static_cast<int>(out.size());
      out.emplace_back();
    }
    out[static_cast<std::size_t>(slot[root])].push_back(pixels[k]);
  }
  saddle_fraction->assign(out.size(), 0.0);
  for (const Saddle& saddle : f.saddles) {
    const int a = f.regions.find(saddle.a), b = f.regions.find(saddle.b);
    if (a == b) continue;
    for (int r : {a, b}) {
      const auto k = static_cast<std::size_t>(slot[static_cast<std::size_t>(r)]);
      const double peak = f.peaks[static_cast<std::size_t>(r)].value;
      if (peak > 0) (*saddle_fraction)[k] = std::max((*saddle_fraction)[k], saddle.value / peak);
    }
  }
  return out;
}

}  // namespace facetlab::vision::detail
