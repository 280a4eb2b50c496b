#include "render/energy_buffer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace facetlab::render {

std::vector<double> gaussian_kernel(double sigma_px) {
  if (!(sigma_px > 0)) return {1.0};
  const int radius = static_cast<int>(std::ceil(4.0 * sigma_px));
  std::vector<double> kernel(2 * radius + 1);
  const double scale = 1.0 / (std::sqrt(2.0) * sigma_px);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) {
    const double weight = 0.5 * (std::erf((i + 0.5) * scale) - std::erf((i - 0.5) * scale));
    kernel[i + radius] = weight;
    sum += weight;
  }
  for (double& weight : kernel) weight /= sum;
  return kernel;
}

std::vector<double> discrete_gaussian_kernel(double sigma_px) {
  if (!(sigma_px > 0)) return {1.0};
  const double t = sigma_px * sigma_px;
  // T(n) ~ (t / 2)^n / n! far out: 10 more taps keep the variance exact to 1e-12.
  const int radius = static_cast<int>(std::ceil(4.0 * sigma_px)) + 10;
  std::vector<double> kernel(2 * radius + 1);
  for (int n = 0; n <= radius; ++n) {
    // exp(-t) I_n(t), even in n; finite for the sharp path's sigmas (< 1 px, photo_renderer.cc).
    kernel[radius + n] = kernel[radius - n] =
        std::exp(-t) * std::cyl_bessel_i(static_cast<double>(n), t);
  }
  double sum = 0;
  for (double weight : kernel) sum += weight;
  for (double& weight : kernel) weight /= sum;
  return kernel;
}

namespace {

using Polygon = std::vector<Eigen::Vector2d>;

// Sutherland-Hodgman: the part of `in` where sign * (p[axis] - limit) <= 0.
void clip_half_plane(const Polygon& in, int axis, double limit, double sign, Polygon* out) {
  out->clear();
  const size_t n = in.size();
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& p = in[k];
    const Eigen::Vector2d& q = in[(k + 1) % n];
    const double dp = sign * (p[axis] - limit);
    const double dq = sign * (q[axis] - limit);
    if (dp <= 0) out->push_back(p);
    if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) out->push_back(p + (q - p) * (dp / (dp - dq)));
  }
}

// Signed area of a simple polygon (shoelace; positive counter-clockwise).
double polygon_area(const Polygon& polygon) {
  double twice_area = 0;
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Eigen::Vector2d& p = polygon[k];
    const Eigen::Vector2d& q = polygon[(k + 1) % polygon.size()];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * twice_area;
}

}  // namespace

double area_splat(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                  double energy, LocalBuffer* buffer, Eigen::Vector2d* moment_error_px) {
  Polygon triangle = {a, b, c};
  double area = polygon_area(triangle);
  if (area < 0) {
    std::swap(triangle[1], triangle[2]);
    area = -area;
  }
  const Eigen::Vector2d centroid = (a + b + c) / 3.0;
  const int u_lo = static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}) + 0.5));
  const int u_hi = static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}) + 0.5));
  const int v_lo = static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}) + 0.5));
  const int v_hi = static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}) + 0.5));
  // A degenerate cell, or one inside a single pixel: all its energy goes to that pixel.
  if (!(area > 1e-12) || (u_lo == u_hi && v_lo == v_hi)) {
    const int u = static_cast<int>(std::floor(centroid.x() + 0.5));
    const int v = static_cast<int>(std::floor(centroid.y() + 0.5));
    if (!buffer->contains(u, v)) return 0.0;
    buffer->at(u, v) += energy;
    if (moment_error_px) *moment_error_px += energy * (centroid - Eigen::Vector2d(u, v));
    return energy;
  }
  double landed = 0;
  Eigen::Vector2d landed_moment = Eigen::Vector2d::Zero();
  Polygon column, piece, scratch;
  for (int u = u_lo; u <= u_hi; ++u) {
    clip_half_plane(triangle, 0, u - 0.5, -1.0, &scratch);
    clip_half_plane(scratch, 0, u + 0.5, 1.0, &column);
    if (column.size() < 3) continue;
    for (int v = v_lo; v <= v_hi; ++v) {
      if (!buffer->contains(u, v)) continue;
      clip_half_plane(column, 1, v - 0.5, -1.0, &scratch);
      clip_half_plane(scratch, 1, v + 0.5, 1.0, &piece);
      if (piece.size() < 3) continue;
      const double share = energy * polygon_area(piece) / area;
      if (!(share > 0)) continue;
      buffer->at(u, v) += share;
      landed += share;
      landed_moment += share * Eigen::Vector2d(u, v);
    }
  }
  if (moment_error_px && landed > 0) *moment_error_px += landed * centroid - landed_moment;
  return landed;
}

double splat(const Eigen::Vector2d& centroid, double energy, LocalBuffer* buffer) {
  const double u_floor = std::floor(centroid.x());
  const double v_floor = std::floor(centroid.y());
  const double fu = centroid.x() - u_floor;
  const double fv = centroid.y() - v_floor;
  const int u = static_cast<int>(u_floor);
  const int v = static_cast<int>(v_floor);
  const std::array<double, 4> weights = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv,
                                         fu * fv};
  const std::array<int, 4> du = {0, 1, 0, 1};
  const std::array<int, 4> dv = {0, 0, 1, 1};
  double landed = 0;
  for (int k = 0; k < 4; ++k) {
    if (weights[k] == 0.0 || !buffer->contains(u + du[k], v + dv[k])) continue;
    const double part = energy * weights[k];
    buffer->at(u + du[k], v + dv[k]) += part;
    landed += part;
  }
  return landed;
}

void blur_buffer(const std::vector<double>& kernel, LocalBuffer* buffer) {
  const int radius = static_cast<int>(kernel.size() / 2);
  if (radius == 0 || buffer->energy.empty()) return;
  std::vector<double> temp(buffer->energy.size(), 0.0);
  const int w = buffer->width;
  const int h = buffer->height;
  for (int v = 0; v < h; ++v) {
    const double* in = &buffer->energy[static_cast<size_t>(v) * w];
    double* out = &temp[static_cast<size_t>(v) * w];
    for (int u = 0; u < w; ++u) {
      if (in[u] == 0.0) continue;
      for (int k = -radius; k <= radius; ++k) {
        const int target = u + k;
        if (target >= 0 && target < w) out[target] += in[u] * kernel[k + radius];
      }
    }
  }
  std::fill(buffer->energy.begin(), buffer->energy.end(), 0.0);
  for (int v = 0; v < h; ++v) {
    const double* in = &temp[static_cast<size_t>(v) * w];
    for (int k = -radius; k <= radius; ++k) {
      const int target = v + k;
      if (target < 0 || target >= h) continue;
      double* out = &buffer->energy[static_cast<size_t>(target) * w];
      const double weight = kernel[k + radius];
      for (int u = 0; u < w; ++u) out[u] += in[u] * weight;
    }
  }
}

}  // namespace facetlab::render
