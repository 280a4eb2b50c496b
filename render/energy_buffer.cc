#include "render/energy_buffer.h"

#include <algorithm>
#include <array>
#include <cmath>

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
