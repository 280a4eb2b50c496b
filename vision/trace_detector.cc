#include "vision/trace_detector.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace facetlab::vision {
namespace {

// |(a, b)| for pixel offsets: std::hypot guards against overflow that pixel coordinates
// cannot reach, at several times the cost, in the per-pixel loops.
inline double length(double a, double b) {
  return std::sqrt(a * a + b * b);
}

// A joint fit of more touching traces than this costs more than it gains (the normal
// equations grow as the square); larger groups are measured one region at a time.
constexpr int kMaxBlend = 8;
constexpr double kTwoLn2 = 1.3862943611198906;  // 2 ln 2: a Gaussian's half-maximum area / (pi s^2)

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

double noise_of(const Planes& planes, int x, int y) {
  return noise_at(*planes.background, x, y);
}

double variance_at(const Planes& planes, int x, int y, double signal) {
  return pixel_variance(noise_of(planes, x, y), signal, planes.gain);
}

bool unusable_at(const Planes& planes, int x, int y) {
  return (planes.flags->at<uchar>(y, x) & kUnusable) != 0;
}

// A pixel of another component (which a trace's window must not take).
bool other_component(const Planes& planes, const Component& own, int x, int y) {
  return (planes.flags->at<uchar>(y, x) & kMember) && !own.contains(x, y);
}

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

// ---- Splitting touching traces: flooding from the brightest pixel down. ----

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

// ---- Measurements. ----

struct RegionSummary {
  cv::Point peak_pixel;
  double peak = 0;
  double centroid_u = 0, centroid_v = 0;  // weighted by the positive values
  double size_sigma_px = 1;               // from the half-maximum area
  double fifth_max_extent_px = 0;  // farthest pixel above a fifth of the peak from the centroid
  double extent_px = 0;            // farthest pixel from the centroid
  int saturated_px = 0;
};

RegionSummary summarise(const Planes& planes, const std::vector<cv::Point>& pixels) {
  RegionSummary s;
  s.peak = -1e300;
  double sw = 0, su = 0, sv = 0;
  for (const auto& p : pixels) {
    const double r = planes.residual->at<float>(p);
    if (r > s.peak) {
      s.peak = r;
      s.peak_pixel = p;
    }
    if (planes.saturated->at<uchar>(p)) ++s.saturated_px;
    if (r > 0) {
      sw += r;
      su += r * p.x;
      sv += r * p.y;
    }
  }
  s.centroid_u = sw > 0 ? su / sw : s.peak_pixel.x;
  s.centroid_v = sw > 0 ? sv / sw : s.peak_pixel.y;
  int half = 0;
  // A fifth of the peak, but well above the noise (at peak SNR 10 a fifth is 2 sigma and
  // noise pixels far out would widen the window for nothing).
  const double fifth =
      std::max(0.2 * s.peak, 5.0 * noise_of(planes, s.peak_pixel.x, s.peak_pixel.y));
  for (const auto& p : pixels) {
    const double d = length(p.x - s.centroid_u, p.y - s.centroid_v);
    s.extent_px = std::max(s.extent_px, d);
    const double r = planes.residual->at<float>(p);
    if (r > 0.5 * s.peak) ++half;
    if (r > fifth) s.fifth_max_extent_px = std::max(s.fifth_max_extent_px, d);
  }
  s.size_sigma_px = std::sqrt(std::max(1, half) / (M_PI * kTwoLn2));
  return s;
}

// The light of one trace in a patch of the image: the residual itself for a trace alone
// in its component, or the residual shared out among touching traces (deblend below).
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

// The component's pixels grown by margin_px (a disc), without other components' pixels
// and clipped to the image: where a trace's light below the grow threshold still is.
// Returns the patch rectangle and the window over it.
cv::Rect grown_window(const Planes& planes, const Component& own, int margin_px, cv::Mat* window) {
  const cv::Rect image(cv::Point(0, 0), planes.flags->size());
  const cv::Rect patch =
      (own.box + cv::Size(2 * margin_px, 2 * margin_px) - cv::Point(margin_px, margin_px)) & image;
  cv::Mat padded =
      cv::Mat::zeros(own.box.height + 2 * margin_px, own.box.width + 2 * margin_px, CV_8U);
  own.own.copyTo(padded(cv::Rect(margin_px, margin_px, own.box.width, own.box.height)));
  if (margin_px > 0) {
    cv::dilate(padded, padded,
               cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                         cv::Size(2 * margin_px + 1, 2 * margin_px + 1)));
  }
  const cv::Point offset = patch.tl() - (own.box.tl() - cv::Point(margin_px, margin_px));
  *window = padded(cv::Rect(offset, patch.size())).clone();
  for (int y = 0; y < patch.height; ++y) {
    uchar* w = window->ptr<uchar>(y);
    for (int x = 0; x < patch.width; ++x) {
      if (w[x] && other_component(planes, own, patch.x + x, patch.y + y)) w[x] = 0;
    }
  }
  return patch;
}

// First moments in a circular window of the given radius with a one-pixel soft edge
// (weight = the part of the pixel inside, approximately), re-centred on the result until
// it moves less than 1e-5 px. For a symmetric trace the fixed point is its centre
// whatever the window cuts off, and for any shape it is the energy centroid once the
// window holds all of the light (the radius rule in moments_radius), so no bias; the
// window only limits the noise. Unusable pixels (saturated, ignored) and pixels outside
// the trace image's window are left out.
bool windowed_moments(const Planes& planes, const TraceImage& image, double radius, Trace* trace) {
  const cv::Rect bounds(image.origin, image.values.size());
  auto box_of = [&](double u, double v) {
    const int x0 = static_cast<int>(std::floor(u - radius - 1));
    const int y0 = static_cast<int>(std::floor(v - radius - 1));
    const int x1 = static_cast<int>(std::ceil(u + radius + 1));
    const int y1 = static_cast<int>(std::ceil(v + radius + 1));
    return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & bounds;
  };
  auto weight = [&](int x, int y, double u, double v) {
    const double a = std::clamp(radius + 0.5 - length(x - u, y - v), 0.0, 1.0);
    if (a <= 0 || !image.in_window(x, y) || unusable_at(planes, x, y)) return 0.0;
    return a;
  };
  double u = trace->u, v = trace->v;
  for (int iteration = 0; iteration < 40; ++iteration) {
    const cv::Rect box = box_of(u, v);
    double f = 0, fu = 0, fv = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
      for (int x = box.x; x < box.x + box.width; ++x) {
        const double a = weight(x, y, u, v);
        if (a <= 0) continue;
        const double r = image.value(x, y);
        f += a * r;
        fu += a * r * x;
        fv += a * r * y;
      }
    }
    if (!(f > 0)) return false;
    const double nu = fu / f, nv = fv / f;
    const double step = length(nu - u, nv - v);
    u = nu;
    v = nv;
    if (length(u - trace->u, v - trace->v) > radius) return false;  // ran off
    if (step < 1e-5) break;
  }
  // Final sums at the converged centre: flux, second moments, and the propagated variance
  // var(u) = sum a^2 var_i (x_i - u)^2 / F^2.
  const cv::Rect box = box_of(u, v);
  double f = 0, var_f = 0, var_u = 0, var_v = 0, muu = 0, mvv = 0, muv = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const double a = weight(x, y, u, v);
      if (a <= 0) continue;
      const double r = image.value(x, y);
      const double var = image.variance(planes, x, y);
      const double du = x - u, dv = y - v;
      f += a * r;
      var_f += a * a * var;
      var_u += a * a * var * du * du;
      var_v += a * a * var * dv * dv;
      muu += a * r * du * du;
      mvv += a * r * dv * dv;
      muv += a * r * du * dv;
    }
  }
  if (!(f > 0)) return false;
  trace->u = u;
  trace->v = v;
  trace->flux = f;
  trace->flux_sigma = std::sqrt(var_f);
  trace->sigma_u_px = std::sqrt(var_u) / f;
  trace->sigma_v_px = std::sqrt(var_v) / f;
  trace->m_uu = muu / f;
  trace->m_vv = mvv / f;
  trace->m_uv = muv / f;
  trace->method = CentroidMethod::kMoments;
  return true;
}

// Radius of the moment window: 2.5 size sigmas (95 % of a Gaussian's flux; the noise
// grows as the window's area) but at least the farthest pixel above a fifth of the peak
// plus a margin for the blurred edge (a Gaussian of 1.5 px leaves 0.3 % of an edge's
// light beyond 1.3 px + 2 px), so that an extended or lopsided polygonal trace (seed 8.1)
// lies wholly inside and the window's fixed point is its energy centroid, not the centre
// of its brightest part. For a Gaussian spot both give ~2.5 sigma. A saturated trace
// measured by moments (failed flank fit) needs its whole extent.
double moments_radius(const RegionSummary& summary, double margin_px, bool saturated) {
  double radius = std::max(2.5, 2.5 * summary.size_sigma_px + 1.0);
  radius = std::max(radius, summary.fifth_max_extent_px + margin_px);
  if (saturated) radius = std::max(radius, summary.extent_px + 1.0);
  return radius;
}

struct FitPixel {
  double x, y, value, weight;
};

// Levenberg-Marquardt on sum w_i (value_i - model_i(p))^2. `model(p, pixel, jacobian_row)`
// returns the model value and fills d model / d p. `valid(p)` rejects unphysical steps.
// Returns false when it does not converge; *covariance gets (J^T W J)^-1.
template <typename Model, typename Valid>
bool levenberg_marquardt(const std::vector<FitPixel>& pixels, Model model, Valid valid,
                         cv::Mat* params, cv::Mat* covariance) {
  const int n = params->rows;
  if (static_cast<int>(pixels.size()) <= n) return false;
  cv::Mat jac_row(1, n, CV_64F);
  auto normal_equations = [&](const cv::Mat& p, cv::Mat* jtj, cv::Mat* jtr) {
    *jtj = cv::Mat::zeros(n, n, CV_64F);
    *jtr = cv::Mat::zeros(n, 1, CV_64F);
    double cost = 0;
    for (const auto& px : pixels) {
      const double m = model(p, px, jac_row.ptr<double>());
      const double r = px.value - m;
      cost += px.weight * r * r;
      const double* j = jac_row.ptr<double>();
      for (int a = 0; a < n; ++a) {
        jtr->at<double>(a) += px.weight * j[a] * r;
        for (int b = a; b < n; ++b) jtj->at<double>(a, b) += px.weight * j[a] * j[b];
      }
    }
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < a; ++b) jtj->at<double>(a, b) = jtj->at<double>(b, a);
    }
    return cost;
  };
  cv::Mat jtj, jtr;
  double cost = normal_equations(*params, &jtj, &jtr);
  double lambda = 1e-3;
  bool converged = false;
  for (int iteration = 0; iteration < 100 && !converged; ++iteration) {
    cv::Mat damped = jtj.clone();
    for (int a = 0; a < n; ++a) damped.at<double>(a, a) *= 1.0 + lambda;
    cv::Mat step;
    if (!cv::solve(damped, jtr, step, cv::DECOMP_CHOLESKY)) {
      lambda *= 10;
      if (lambda > 1e12) return false;
      continue;
    }
    const cv::Mat trial = *params + step;
    cv::Mat trial_jtj, trial_jtr;
    if (!valid(trial)) {
      lambda *= 10;
      if (lambda > 1e12) return false;
      continue;
    }
    const double trial_cost = normal_equations(trial, &trial_jtj, &trial_jtr);
    if (trial_cost <= cost) {
      converged = cost - trial_cost <= 1e-10 * cost + 1e-12;
      *params = trial;
      cost = trial_cost;
      jtj = trial_jtj;
      jtr = trial_jtr;
      lambda = std::max(1e-9, lambda / 10);
    } else {
      lambda *= 10;
      converged = lambda > 1e10;
    }
  }
  return cv::invert(jtj, *covariance, cv::DECOMP_CHOLESKY) != 0;
}

// Elliptical Gaussian A exp(-(a dx^2 + 2 b dx dy + c dy^2) / 2); p = (A, u0, v0, a, b, c).
double elliptical_gaussian(const cv::Mat& p, const FitPixel& px, double* j) {
  const double* q = p.ptr<double>();
  const double dx = px.x - q[1], dy = px.y - q[2];
  const double e = std::exp(-0.5 * (q[3] * dx * dx + 2 * q[4] * dx * dy + q[5] * dy * dy));
  const double m = q[0] * e;
  j[0] = e;
  j[1] = m * (q[3] * dx + q[4] * dy);
  j[2] = m * (q[4] * dx + q[5] * dy);
  j[3] = -0.5 * m * dx * dx;
  j[4] = -m * dx * dy;
  j[5] = -0.5 * m * dy * dy;
  return m;
}

// A saturated trace: fit the unsaturated flank (pixels at or next to saturation are
// unusable) in the trace's window, start from the plateau's centre and a straight-line fit
// of ln(value) against the squared distance.
bool fit_saturated(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                   const std::vector<cv::Point>& pixels, Trace* trace) {
  double su = 0, sv = 0;
  int count = 0;
  for (const auto& p : pixels) {
    if (!planes.saturated->at<uchar>(p)) continue;
    su += p.x;
    sv += p.y;
    ++count;
  }
  if (count == 0) return false;
  const double u0 = su / count, v0 = sv / count;
  const double plateau_radius = std::sqrt(count / M_PI);
  // Fit radius: the plateau plus a flank wide enough for the slope, within the trace's
  // extent (farther out a polygon's flank is no Gaussian's).
  double extent = 0;
  for (const auto& p : pixels) extent = std::max(extent, length(p.x - u0, p.y - v0));
  const double radius = std::min(extent + 2.0, plateau_radius + 4.0 * summary.size_sigma_px + 6.0);
  std::vector<FitPixel> fit;
  // ln r = ln A - d^2 / (2 s^2), weighted by r^2 / var (the variance of ln r is var / r^2).
  double s0 = 0, s1 = 0, s2 = 0, t0 = 0, t1 = 0;
  for (int y = image.origin.y; y < image.origin.y + image.values.rows; ++y) {
    for (int x = image.origin.x; x < image.origin.x + image.values.cols; ++x) {
      if (!image.in_window(x, y) || unusable_at(planes, x, y)) continue;
      if (length(x - u0, y - v0) > radius) continue;
      // Of a deblended trace only the pixels that are mostly its own: the model knows
      // nothing of the shares, and a pixel given away would pin it to zero.
      const double share = image.share_at(x, y);
      if (share < 0.5) continue;
      const double r = image.value(x, y);
      const double var = variance_at(planes, x, y, r / share);
      fit.push_back({static_cast<double>(x), static_cast<double>(y), r, 1.0 / var});
      if (r * r > 25 * var) {
        const double d2 = (x - u0) * (x - u0) + (y - v0) * (y - v0);
        const double w = r * r / var;
        s0 += w;
        s1 += w * d2;
        s2 += w * d2 * d2;
        t0 += w * std::log(r);
        t1 += w * d2 * std::log(r);
      }
    }
  }
  const double det = s0 * s2 - s1 * s1;
  double amplitude = 2 * summary.peak,
         inverse_s2 = 1.0 / (summary.size_sigma_px * summary.size_sigma_px);
  if (det > 0) {
    const double slope = (s0 * t1 - s1 * t0) / det;
    const double intercept = (t0 - slope * s1) / s0;
    if (slope < 0) {
      inverse_s2 = -2 * slope;
      amplitude = std::exp(intercept);
    }
  }
  cv::Mat params = (cv::Mat_<double>(6, 1) << amplitude, u0, v0, inverse_s2, 0.0, inverse_s2);
  cv::Mat covariance;
  auto valid = [&](const cv::Mat& p) {
    const double* q = p.ptr<double>();
    return q[0] > 0 && q[3] > 0 && q[5] > 0 && q[3] * q[5] - q[4] * q[4] > 0 &&
           length(q[1] - u0, q[2] - v0) < radius;
  };
  if (!levenberg_marquardt(fit, elliptical_gaussian, valid, &params, &covariance)) return false;
  const double* q = params.ptr<double>();
  trace->u = q[1];
  trace->v = q[2];
  trace->sigma_u_px = std::sqrt(covariance.at<double>(1, 1));
  trace->sigma_v_px = std::sqrt(covariance.at<double>(2, 2));
  // Flux: the data where usable, the model where the pixels clipped (the saturated core
  // and the ring next to it; ignored pixels count for nothing).
  double flux = 0, var_flux = 0;
  for (int y = image.origin.y; y < image.origin.y + image.values.rows; ++y) {
    for (int x = image.origin.x; x < image.origin.x + image.values.cols; ++x) {
      if (!image.in_window(x, y)) continue;
      const uchar f = planes.flags->at<uchar>(y, x);
      if (f & kIgnored) continue;
      if (f & kNearSaturation) {
        double j[6];
        flux += image.share_at(x, y) * elliptical_gaussian(params, {double(x), double(y), 0, 0}, j);
        continue;
      }
      flux += image.value(x, y);
      var_flux += image.variance(planes, x, y);
    }
  }
  trace->flux = flux;
  trace->flux_sigma = std::sqrt(var_flux);
  const double determinant = q[3] * q[5] - q[4] * q[4];
  trace->m_uu = q[5] / determinant;
  trace->m_vv = q[3] / determinant;
  trace->m_uv = -q[4] / determinant;
  trace->peak_snr = q[0] / noise_of(planes, summary.peak_pixel.x, summary.peak_pixel.y);
  trace->method = CentroidMethod::kGaussianFit;
  return true;
}

// One trace measured by moments over its window, or by a flank fit when saturated; a
// failed fit falls back to moments, and failed moments to the weighted centroid of the
// region.
Trace measure_single(const Planes& planes, const TraceImage& image, const RegionSummary& summary,
                     const std::vector<cv::Point>& pixels, double margin_px) {
  Trace t;
  t.u = summary.centroid_u;
  t.v = summary.centroid_v;
  t.area_px = static_cast<int>(pixels.size());
  t.saturated_px = summary.saturated_px;
  t.saturated = summary.saturated_px > 0;
  t.peak_snr = summary.peak / noise_of(planes, summary.peak_pixel.x, summary.peak_pixel.y);
  if (t.saturated && fit_saturated(planes, image, summary, pixels, &t)) return t;
  Trace trial = t;
  if (windowed_moments(planes, image, moments_radius(summary, margin_px, t.saturated), &trial)) {
    return trial;
  }
  double f = 0;
  for (const auto& p : pixels) f += std::max(0.0f, planes.residual->at<float>(p));
  t.flux = f;
  t.sigma_u_px = t.sigma_v_px = summary.size_sigma_px / std::sqrt(std::max(1.0, t.peak_snr));
  return t;
}

// Circular Gaussians sum_k A_k exp(-|x - c_k|^2 / (2 s_k^2)); p = (A, u, v, s) per trace.
double gaussian_blend(const cv::Mat& p, const FitPixel& px, double* j) {
  const int k_count = p.rows / 4;
  const double* q = p.ptr<double>();
  double total = 0;
  for (int k = 0; k < k_count; ++k) {
    const double a = q[4 * k], u = q[4 * k + 1], v = q[4 * k + 2], s = q[4 * k + 3];
    const double dx = px.x - u, dy = px.y - v;
    const double d2 = dx * dx + dy * dy;
    const double e = std::exp(-0.5 * d2 / (s * s));
    const double m = a * e;
    j[4 * k] = e;
    j[4 * k + 1] = m * dx / (s * s);
    j[4 * k + 2] = m * dy / (s * s);
    j[4 * k + 3] = m * d2 / (s * s * s);
    total += m;
  }
  return total;
}

double one_gaussian(const cv::Mat& p, int k, double x, double y) {
  const double* q = p.ptr<double>() + 4 * k;
  const double dx = x - q[1], dy = y - q[2];
  return q[0] * std::exp(-0.5 * (dx * dx + dy * dy) / (q[3] * q[3]));
}

// Touching traces: a joint fit of circular Gaussians over the component and a margin;
// each trace's flux is the data shared out in proportion to the fitted models.
bool fit_blend(const Planes& planes, const Component& own,
               const std::vector<RegionSummary>& summaries,
               const std::vector<std::vector<cv::Point>>& regions, cv::Rect component_box,
               std::vector<Trace>* traces) {
  const int k_count = static_cast<int>(summaries.size());
  if (k_count > kMaxBlend) return false;
  cv::Mat params(4 * k_count, 1, CV_64F);
  for (int k = 0; k < k_count; ++k) {
    const auto& s = summaries[static_cast<std::size_t>(k)];
    params.at<double>(4 * k) = std::max(s.peak, 1e-6);
    params.at<double>(4 * k + 1) = s.peak_pixel.x;
    params.at<double>(4 * k + 2) = s.peak_pixel.y;
    params.at<double>(4 * k + 3) = std::max(0.7, s.size_sigma_px);
  }
  const cv::Mat start = params.clone();
  const int margin = 3;
  const cv::Rect box =
      (component_box + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
      cv::Rect(cv::Point(0, 0), planes.residual->size());
  std::vector<FitPixel> fit;
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (!(!unusable_at(planes, x, y) && !other_component(planes, own, x, y))) continue;
      const double r = planes.residual->at<float>(y, x);
      fit.push_back({double(x), double(y), r, 1.0 / variance_at(planes, x, y, r)});
    }
  }
  auto valid = [&](const cv::Mat& p) {
    for (int k = 0; k < k_count; ++k) {
      const double a = p.at<double>(4 * k), s = p.at<double>(4 * k + 3);
      const double moved = length(p.at<double>(4 * k + 1) - start.at<double>(4 * k + 1),
                                  p.at<double>(4 * k + 2) - start.at<double>(4 * k + 2));
      if (!(a > 0) || !(s > 0.3) || !(s < 100) || !(moved < 3.0)) return false;
    }
    return true;
  };
  cv::Mat covariance;
  if (!levenberg_marquardt(fit, gaussian_blend, valid, &params, &covariance)) return false;
  std::vector<double> flux(static_cast<std::size_t>(k_count), 0.0);
  std::vector<double> var_flux(static_cast<std::size_t>(k_count), 0.0);
  std::vector<double> shares(static_cast<std::size_t>(k_count));
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (other_component(planes, own, x, y)) continue;
      double total = 0;
      for (int k = 0; k < k_count; ++k) {
        shares[static_cast<std::size_t>(k)] = one_gaussian(params, k, x, y);
        total += shares[static_cast<std::size_t>(k)];
      }
      if (!(total > 0)) continue;
      const bool clipped = unusable_at(planes, x, y);
      if (clipped && !planes.saturated->at<uchar>(y, x) && !own.contains(x, y)) continue;
      const double r = clipped ? total : planes.residual->at<float>(y, x);
      const double var = clipped ? 0.0 : variance_at(planes, x, y, r);
      for (int k = 0; k < k_count; ++k) {
        const double share = shares[static_cast<std::size_t>(k)] / total;
        flux[static_cast<std::size_t>(k)] += share * r;
        var_flux[static_cast<std::size_t>(k)] += share * share * var;
      }
    }
  }
  for (int k = 0; k < k_count; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    Trace t;
    t.u = params.at<double>(4 * k + 1);
    t.v = params.at<double>(4 * k + 2);
    t.sigma_u_px = std::sqrt(covariance.at<double>(4 * k + 1, 4 * k + 1));
    t.sigma_v_px = std::sqrt(covariance.at<double>(4 * k + 2, 4 * k + 2));
    t.flux = flux[ks];
    t.flux_sigma = std::sqrt(var_flux[ks]);
    const double s = params.at<double>(4 * k + 3);
    t.m_uu = t.m_vv = s * s;
    t.m_uv = 0;
    t.area_px = static_cast<int>(regions[ks].size());
    t.saturated_px = summaries[ks].saturated_px;
    t.saturated = t.saturated_px > 0;
    t.peak_snr = (t.saturated ? params.at<double>(4 * k) : summaries[ks].peak) /
                 noise_of(planes, summaries[ks].peak_pixel.x, summaries[ks].peak_pixel.y);
    t.method = CentroidMethod::kBlendFit;
    t.blended = true;
    traces->push_back(t);
  }
  return true;
}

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
// of real stones (seed 8.1); the templates only assume each trace is roughly point-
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

double estimate_gain(const Background& background, const DetectOptions& options) {
  if (options.gain_e_per_dn > 0) return options.gain_e_per_dn;
  // A photon-limited background of level L (DN above black) has variance L / gain; read
  // noise only adds variance, so this errs toward more photon noise (larger sigmas).
  const double above_black = background.median_level - options.black_level_dn;
  const double variance = background.median_noise * background.median_noise;
  if (!(above_black > 0) || !(variance > 0)) return 1.0;
  return std::clamp(above_black / variance, 1e-3, 1e6);
}

// The detection proper; `residual` is the buffer the residual is written to, which may be
// image.values itself (detect_traces(LinearImage&&)).
DetectionResult detect(const LinearImage& image, cv::Mat residual, const DetectOptions& options) {
  const cv::Mat& values = image.values;
  DetectionResult result;
  result.saturation_level = image.saturation_level;
  result.saturated = image.saturated;
  result.ignored = ignored_pixels(values.size(), options);
  result.mask = options.mask;
  result.hole = options.hole;
  // At or next to saturation, or ignored: neither background nor centre may use these.
  cv::Mat flags = initial_flags(image.saturated, result.ignored);

  // One background pass: sigma clipping drops the trace pixels of a cell, and a cell a
  // trace dominates is replaced by its neighbours' median. A second pass on the residual
  // with everything above 3 sigma masked (refine_background) also removes the traces'
  // faint halos; its grid adds to the first (the interpolation is linear in the grid).
  result.background = estimate_background(values, flags, options.background);
  subtract_background(values, result.background, residual);
  if (options.refine_background) {
    cv::Mat bright = cv::Mat::zeros(values.size(), CV_8U);
    threshold_filtered(residual, result.background, image.saturated, options.smoothing_sigma_px,
                       3.0, 3.0, 255, 255, bright, nullptr);
    cv::dilate(bright, bright, cv::Mat::ones(7, 7, CV_8U));
    bright |= flags;
    Background correction = estimate_background(residual, bright, options.background);
    subtract_background(residual, correction, residual);
    correction.level_grid += result.background.level_grid;
    std::vector<float> levels(correction.level_grid.begin<float>(),
                              correction.level_grid.end<float>());
    std::nth_element(levels.begin(),
                     levels.begin() + static_cast<std::ptrdiff_t>(levels.size() / 2), levels.end());
    correction.median_level = levels[levels.size() / 2];
    result.background = correction;
  }
  result.gain_e_per_dn = estimate_gain(result.background, options);

  std::vector<cv::Point> seeds;
  threshold_filtered(residual, result.background, image.saturated, options.smoothing_sigma_px,
                     options.min_snr, options.grow_snr, kSeed, kGrow, flags, &seeds);
  const std::vector<Component> components = grow_components(seeds, flags);

  Planes planes;
  planes.residual = &residual;
  planes.background = &result.background;
  planes.flags = &flags;
  planes.saturated = &image.saturated;
  planes.gain = result.gain_e_per_dn;
  for (const Component& component : components) {
    const std::vector<cv::Point>& pixels = component.pixels;
    if (static_cast<int>(pixels.size()) < options.min_area_px) continue;
    std::vector<double> saddle_fraction;
    const auto regions = split_component(planes, pixels, component.box, options, &saddle_fraction);
    std::vector<RegionSummary> summaries;
    for (const auto& region : regions) summaries.push_back(summarise(planes, region));
    const double margin = options.window_margin_px;
    if (regions.size() > 1) {
      // Traces that overlap little (rendered polygons whose blurred wings touch) are shared
      // out by symmetric templates, which assume no shape; traces that overlap much (the
      // saddle high on both) are fitted as Gaussians, which the templates cannot separate.
      const double overlap = *std::max_element(saddle_fraction.begin(), saddle_fraction.end());
      if (overlap > options.blend_fit_saddle_fraction &&
          fit_blend(planes, component, summaries, regions, component.box, &result.traces)) {
        continue;
      }
      for (const Trace& t : deblend(planes, component, regions, summaries, margin)) {
        result.traces.push_back(t);
      }
      continue;
    }
    // The window reaches the moment circle (which may go beyond the component's pixels).
    const RegionSummary& summary = summaries[0];
    const double reach =
        moments_radius(summary, margin, summary.saturated_px > 0) - summary.extent_px;
    TraceImage alone;
    const cv::Rect patch = grown_window(
        planes, component, static_cast<int>(std::ceil(std::max(margin, reach))) + 1, &alone.window);
    alone.values = residual(patch);
    alone.origin = patch.tl();
    result.traces.push_back(measure_single(planes, alone, summary, regions[0], margin));
  }
  for (auto& t : result.traces) {
    t.sigma_px = std::sqrt(0.5 * (t.sigma_u_px * t.sigma_u_px + t.sigma_v_px * t.sigma_v_px));
    t.size_sigma_px = std::sqrt(std::max(0.0, 0.5 * (t.m_uu + t.m_vv)));
  }
  std::sort(result.traces.begin(), result.traces.end(),
            [](const Trace& a, const Trace& b) { return a.flux > b.flux; });
  for (std::size_t i = 0; i < result.traces.size(); ++i) result.traces[i].id = static_cast<int>(i);

  // The flags say ignored (kIgnored) for every pixel result.ignored does.
  long considered = 0, saturated_considered = 0;
  for (int y = 0; y < values.rows; ++y) {
    const uchar* sat = image.saturated.ptr<uchar>(y);
    const uchar* f = flags.ptr<uchar>(y);
    for (int x = 0; x < values.cols; ++x) {
      const bool ignored = (f[x] & kIgnored) != 0;
      considered += ignored ? 0 : 1;
      saturated_considered += (sat[x] && !ignored) ? 1 : 0;
    }
  }
  result.saturated_fraction =
      considered > 0 ? static_cast<double>(saturated_considered) / static_cast<double>(considered)
                     : 0;
  result.residual = residual;
  result.components = flags;
  return result;
}

}  // namespace

DetectionResult detect_traces(const LinearImage& image, const DetectOptions& options) {
  return detect(image, cv::Mat(image.values.size(), CV_32F), options);
}

DetectionResult detect_traces(LinearImage&& image, const DetectOptions& options) {
  const LinearImage consumed = std::move(image);
  return detect(consumed, consumed.values, options);
}

}  // namespace facetlab::vision
