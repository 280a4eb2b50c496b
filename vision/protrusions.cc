#include "vision/protrusions.h"

#include <algorithm>
#include <cmath>

#include "util/math.h"

namespace facetlab::vision {
namespace {

// |(a, b)| for pixel offsets: std::hypot guards against overflow that pixel coordinates
// cannot reach, at several times the cost, in the per-pixel loops.
inline double length(double a, double b) {
  return std::sqrt(a * a + b * b);
}

struct AnnulusPixel {
  double du, dv, angle, remainder, variance;
  int ring;
};

// A trace's own shape as an ellipse from its second moments: rho(du, dv) =
// sqrt(d^T M^-1 d) x (det M)^(1/4), a distance in pixels that is the same all round the
// trace's elliptical level lines (for a round trace, the plain distance). Rings of equal
// rho follow an elongated trace's outline, so its own light does not read as streaks
// off its ends. The axis ratio is capped at 10 (a degenerate fit, a line).
struct Shape {
  double a = 1, b = 0, c = 1;  // rho^2 = a du^2 + 2 b du dv + c dv^2
  double stretch = 1;          // largest |d| / rho: (major / minor)^(1/4)
  double rho(double du, double dv) const {
    return std::sqrt(std::max(0.0, a * du * du + 2 * b * du * dv + c * dv * dv));
  }
};

Shape shape_of(const Trace& t) {
  double uu = t.m_uu, vv = t.m_vv, uv = t.m_uv;
  const double mean = 0.5 * (uu + vv);
  const double half_gap = std::sqrt(0.25 * (uu - vv) * (uu - vv) + uv * uv);
  double major = mean + half_gap, minor = mean - half_gap;
  if (!std::isfinite(major) || !(major > 0)) return {};
  minor = std::max(minor, major / 100.0);  // axis ratio <= 10
  // Rebuild M with the capped minor axis, then rho^2 = sqrt(det M) d^T M^-1 d.
  const double angle = 0.5 * std::atan2(2 * uv, uu - vv);
  const double cs = std::cos(angle), sn = std::sin(angle);
  uu = major * cs * cs + minor * sn * sn;
  vv = major * sn * sn + minor * cs * cs;
  uv = (major - minor) * cs * sn;
  const double det = major * minor;
  const double scale = std::sqrt(det) / det;
  return {vv * scale, -uv * scale, uu * scale, std::pow(major / minor, 0.25)};
}

// Whitened extent of a trace in rho: the farthest rho of its light above the noise, for a
// Gaussian-like fall-off of the (geometric mean) size sigma from its peak SNR, plus its
// plateau when saturated; never less than 4 size sigmas. Used to keep neighbours' light
// out of a trace's annulus (a bright neighbour's wing reaches far).
double reach_rho(const Trace& t) {
  const double sigma = std::max(0.8, t.size_sigma_px);
  const double sigmas = std::max(4.0, std::sqrt(2.0 * std::log(std::max(1.0, t.peak_snr))));
  const double plateau = t.saturated ? std::sqrt(t.saturated_px / kPi) : 0.0;
  return plateau + sigmas * sigma + 2.0;
}

double wrap_angle(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

// Radius of the disc a trace occupies: its core and, when saturated, the plateau.
double disc_radius(const Trace& t, double sigmas) {
  const double plateau = t.saturated ? std::sqrt(t.saturated_px / kPi) : 0.0;
  return plateau + sigmas * std::max(0.8, t.size_sigma_px);
}

// Pixel box holding rho <= radius around a trace, clipped to the image.
cv::Rect rho_box(const Trace& t, const Shape& shape, double radius, cv::Size size) {
  const double reach = radius * shape.stretch + 1;
  const int x0 = std::max(0, static_cast<int>(std::floor(t.u - reach)));
  const int y0 = std::max(0, static_cast<int>(std::floor(t.v - reach)));
  const int x1 = std::min(size.width - 1, static_cast<int>(std::ceil(t.u + reach)));
  const int y1 = std::min(size.height - 1, static_cast<int>(std::ceil(t.v + reach)));
  return cv::Rect(x0, y0, std::max(0, x1 - x0 + 1), std::max(0, y1 - y0 + 1));
}

bool ignored_at(const DetectionResult& result, int x, int y) {
  return !result.ignored.empty() && result.ignored.at<uchar>(y, x) != 0;
}

// Where the trace's own profile has fallen to the noise: the first 1-px ring of rho, from
// `start` out, whose median is below 1.5 x the background noise (at most `limit`). The
// streaks are measured from there, where they are not drowned in the core's photon noise.
double core_edge_radius(const DetectionResult& result, const cv::Mat& saturated, const Trace& t,
                        const Shape& shape, double start, double limit) {
  const cv::Mat& residual = result.residual;
  const cv::Rect box = rho_box(t, shape, limit, residual.size());
  const int rings = static_cast<int>(std::ceil(limit)) + 1;
  std::vector<std::vector<double>> ring_values(static_cast<std::size_t>(rings));
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const double d = shape.rho(x - t.u, y - t.v);
      if (d < start || d >= limit || ignored_at(result, x, y) || saturated.at<uchar>(y, x)) {
        continue;
      }
      ring_values[static_cast<std::size_t>(d)].push_back(result.residual.at<float>(y, x));
    }
  }
  const int cx = std::clamp(static_cast<int>(std::lround(t.u)), 0, residual.cols - 1);
  const int cy = std::clamp(static_cast<int>(std::lround(t.v)), 0, residual.rows - 1);
  const double noise = noise_at(result.background, cx, cy);
  for (int r = static_cast<int>(start); r < rings; ++r) {
    auto& values = ring_values[static_cast<std::size_t>(r)];
    if (values.empty()) continue;
    if (upper_median_in_place(values) < 1.5 * noise) return std::max(start, static_cast<double>(r));
  }
  return limit;
}

// Pixels of the annulus inner <= rho <= outer with the trace's own profile (median per
// 1-px ring of rho) removed; other traces' light (rho of theirs within their reach),
// ignored and saturated pixels are left out.
std::vector<AnnulusPixel> annulus_remainder(const DetectionResult& result, const cv::Mat& saturated,
                                            std::size_t index, const Shape& shape, double inner,
                                            double outer) {
  const Trace& t = result.traces[index];
  const cv::Mat& residual = result.residual;
  const cv::Rect box = rho_box(t, shape, outer, residual.size());
  // Other traces close enough to reach into the annulus.
  struct Other {
    cv::Point2d centre;
    Shape shape;
    double reach;
  };
  std::vector<Other> others;
  for (std::size_t j = 0; j < result.traces.size(); ++j) {
    if (j == index) continue;
    const Trace& o = result.traces[j];
    const Shape o_shape = shape_of(o);
    const double reach = reach_rho(o);
    if (length(o.u - t.u, o.v - t.v) < outer * shape.stretch + reach * o_shape.stretch + 2) {
      others.push_back({{o.u, o.v}, o_shape, reach});
    }
  }
  std::vector<AnnulusPixel> pixels;
  const int rings = static_cast<int>(std::ceil(outer - inner)) + 1;
  std::vector<std::vector<double>> ring_values(static_cast<std::size_t>(rings));
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const double du = x - t.u, dv = y - t.v;
      const double d = shape.rho(du, dv);
      if (d < inner || d > outer) continue;
      if (ignored_at(result, x, y) || saturated.at<uchar>(y, x)) continue;
      bool covered = false;
      for (const auto& o : others) {
        covered = covered || o.shape.rho(x - o.centre.x, y - o.centre.y) < o.reach;
      }
      if (covered) continue;
      const double value = result.residual.at<float>(y, x);
      const double noise = noise_at(result.background, x, y);
      const int ring = std::min(rings - 1, static_cast<int>(d - inner));
      pixels.push_back({du, dv, std::atan2(dv, du), value,
                        pixel_variance(noise, value, result.gain_e_per_dn), ring});
      ring_values[static_cast<std::size_t>(ring)].push_back(value);
    }
  }
  std::vector<double> ring_median(static_cast<std::size_t>(rings));
  for (int r = 0; r < rings; ++r) {
    auto& values = ring_values[static_cast<std::size_t>(r)];
    ring_median[static_cast<std::size_t>(r)] = values.empty() ? 0.0 : upper_median_in_place(values);
  }
  for (auto& p : pixels) p.remainder -= ring_median[static_cast<std::size_t>(p.ring)];
  return pixels;
}

// Refines a streak's direction: in a strip of fixed width along the current direction,
// each 1-px step outward gives the streak's intensity-weighted offset across the strip;
// offset / distance is that step's angle error, and the steps are averaged with
// inverse-variance weights (a faint outer step counts little). Re-centred until it stops.
double refine_direction(const std::vector<AnnulusPixel>& pixels, double angle, double inner,
                        double outer, double half_width_px, double* flux, double* variance) {
  const int steps = static_cast<int>(std::ceil(outer - inner)) + 1;
  std::vector<double> s(static_cast<std::size_t>(steps)), n(static_cast<std::size_t>(steps)),
      v(static_cast<std::size_t>(steps)), r(static_cast<std::size_t>(steps));
  auto strip = [&](double a, auto&& visit) {
    const double c = std::cos(a), si = std::sin(a);
    for (const auto& p : pixels) {
      const double along = p.du * c + p.dv * si;
      const double across = -p.du * si + p.dv * c;
      if (along <= 0 || std::fabs(across) > half_width_px) continue;
      visit(p, along, across);
    }
  };
  for (int iteration = 0; iteration < 8; ++iteration) {
    std::fill(s.begin(), s.end(), 0.0);
    std::fill(n.begin(), n.end(), 0.0);
    std::fill(v.begin(), v.end(), 0.0);
    std::fill(r.begin(), r.end(), 0.0);
    strip(angle, [&](const AnnulusPixel& p, double along, double across) {
      const auto k =
          static_cast<std::size_t>(std::clamp(static_cast<int>(along - inner), 0, steps - 1));
      s[k] += p.remainder;
      n[k] += p.remainder * across;
      r[k] += p.remainder * along;
    });
    std::vector<double> offset(static_cast<std::size_t>(steps), 0.0);
    for (std::size_t k = 0; k < s.size(); ++k) offset[k] = s[k] > 0 ? n[k] / s[k] : 0.0;
    strip(angle, [&](const AnnulusPixel& p, double along, double across) {
      const auto k =
          static_cast<std::size_t>(std::clamp(static_cast<int>(along - inner), 0, steps - 1));
      v[k] += p.variance * (across - offset[k]) * (across - offset[k]);
    });
    double sum_w = 0, sum_wd = 0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (!(s[k] > 0) || !(v[k] > 0)) continue;
      const double distance = r[k] / s[k];
      if (!(distance > 0)) continue;
      const double delta = std::atan2(offset[k], distance);
      const double var_delta = v[k] / (s[k] * s[k] * distance * distance);
      sum_w += 1 / var_delta;
      sum_wd += delta / var_delta;
    }
    if (!(sum_w > 0)) break;
    const double delta = sum_wd / sum_w;
    angle = wrap_angle(angle + delta);
    if (std::fabs(delta) < 1e-6) break;
  }
  *flux = 0;
  *variance = 0;
  strip(angle, [&](const AnnulusPixel& p, double, double) {
    *flux += p.remainder;
    *variance += p.variance;
  });
  return angle;
}

// Significance of a streak in the outer part of the annulus (rho at least `from_px` past
// its inner edge), in the strip along its direction: a streak leaves the trace, while what
// is left of the trace's own light beyond the ellipse of its moments (the corner of a
// polygon, a lopsided end) stays close to its edge, where the blur has it.
double outer_significance(const std::vector<AnnulusPixel>& pixels, double angle,
                          double half_width_px, double from_px) {
  const double c = std::cos(angle), si = std::sin(angle);
  double flux = 0, variance = 0;
  for (const auto& p : pixels) {
    if (p.ring < from_px) continue;
    const double along = p.du * c + p.dv * si;
    const double across = -p.du * si + p.dv * c;
    if (along <= 0 || std::fabs(across) > half_width_px) continue;
    flux += p.remainder;
    variance += p.variance;
  }
  return variance > 0 ? flux / std::sqrt(variance) : 0.0;
}

std::vector<Protrusion> protrusions_of(const DetectionResult& result, const cv::Mat& saturated,
                                       std::size_t index, const ProtrusionOptions& options) {
  const Trace& t = result.traces[index];
  const double plateau = t.saturated ? std::sqrt(t.saturated_px / kPi) : 0.0;
  const double start = std::max(options.min_inner_radius_px, plateau + 1.0);
  const Shape shape = shape_of(t);
  const double inner = core_edge_radius(result, saturated, t, shape, start,
                                        std::max(start, disc_radius(t, options.core_sigmas) + 1.0));
  const double outer = inner + options.annulus_width_px;
  const auto pixels = annulus_remainder(result, saturated, index, shape, inner, outer);
  const int bins = std::max(12, options.angle_bins);
  const double bin_width = 2 * kPi / bins;
  std::vector<double> sum(static_cast<std::size_t>(bins), 0.0),
      var(static_cast<std::size_t>(bins), 0.0);
  for (const auto& p : pixels) {
    const int b = static_cast<int>(std::floor((p.angle + kPi) / bin_width)) % bins;
    sum[static_cast<std::size_t>(b)] += p.remainder;
    var[static_cast<std::size_t>(b)] += p.variance;
  }
  // Significance over a wedge as wide as a 2.5 px streak at the inner radius.
  const int half_bins =
      std::max(1, static_cast<int>(std::round(std::atan2(2.5, inner) / bin_width)));
  std::vector<double> z(static_cast<std::size_t>(bins), 0.0);
  for (int b = 0; b < bins; ++b) {
    double s = 0, v = 0;
    for (int k = -half_bins; k <= half_bins; ++k) {
      const auto i = static_cast<std::size_t>((b + k + bins) % bins);
      s += sum[i];
      v += var[i];
    }
    z[static_cast<std::size_t>(b)] = v > 0 ? s / std::sqrt(v) : 0;
  }
  std::vector<int> candidates;
  for (int b = 0; b < bins; ++b) {
    const double zb = z[static_cast<std::size_t>(b)];
    if (zb < options.min_snr) continue;
    bool peak = true;
    for (int k = -half_bins; k <= half_bins && peak; ++k) {
      const double other = z[static_cast<std::size_t>((b + k + bins) % bins)];
      peak = k == 0 || other < zb || (other == zb && k > 0);
    }
    if (peak) candidates.push_back(b);
  }
  std::sort(candidates.begin(), candidates.end(), [&](int a, int b) {
    return z[static_cast<std::size_t>(a)] > z[static_cast<std::size_t>(b)];
  });
  std::vector<Protrusion> out;
  for (int b : candidates) {
    if (static_cast<int>(out.size()) >= options.max_per_trace) break;
    // Parabolic interpolation of the peak bin, then the structure-tensor refinement.
    const double zl = z[static_cast<std::size_t>((b - 1 + bins) % bins)];
    const double zc = z[static_cast<std::size_t>(b)];
    const double zr = z[static_cast<std::size_t>((b + 1) % bins)];
    const double curvature = zl - 2 * zc + zr;
    const double offset = curvature < 0 ? 0.5 * (zl - zr) / curvature : 0.0;
    const double first_guess = -kPi + (b + 0.5 + offset) * bin_width;
    Protrusion p;
    double variance = 0;
    p.angle_rad = refine_direction(pixels, first_guess, inner, outer, options.strip_half_width_px,
                                   &p.flux, &variance);
    p.snr = variance > 0 ? p.flux / std::sqrt(variance) : 0;
    p.strength = t.flux > 0 ? p.flux / t.flux : 0;
    const double outer_z = outer_significance(pixels, p.angle_rad, options.strip_half_width_px,
                                              options.annulus_width_px / 3.0);
    bool distinct = p.snr >= options.min_snr && outer_z >= options.min_outer_snr;
    for (const auto& q : out) {
      distinct = distinct &&
                 std::fabs(wrap_angle(q.angle_rad - p.angle_rad)) >= options.min_separation_rad;
    }
    if (distinct) out.push_back(p);
  }
  return out;
}

}  // namespace

std::vector<std::vector<Protrusion>> find_protrusions(const DetectionResult& result,
                                                      const cv::Mat& saturated,
                                                      const ProtrusionOptions& options) {
  std::vector<std::vector<Protrusion>> out;
  out.reserve(result.traces.size());
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    out.push_back(protrusions_of(result, saturated, i, options));
  }
  return out;
}

}  // namespace facetlab::vision
