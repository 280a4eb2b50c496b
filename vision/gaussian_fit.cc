#include "vision/gaussian_fit.h"

#include <algorithm>
#include <cmath>

#include "util/math.h"

namespace facetlab::vision::detail {
namespace {

// A joint fit of more touching traces than this costs more than it gains (the normal
// equations grow as the square); larger groups are measured one region at a time.
constexpr int kMaxBlend = 8;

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

}  // namespace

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
  const double plateau_radius = std::sqrt(count / kPi);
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

}  // namespace facetlab::vision::detail
