#pragma once

// A trace's energy as the photo renderer draws it: cells splatted into the trace's own pixel
// buffer, then blurred by the screen's scatter and the lens defocus (render/photo_renderer.h).

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace facetlab::render {

// Discrete Gaussian: the normal distribution integrated over each pixel, truncated at
// radius ceil(4 sigma) and scaled to sum 1, so blurring moves energy but never loses it.
std::vector<double> gaussian_kernel(double sigma_px);

// A trace's own energy buffer: pixels [u0, u0 + width) x [v0, v0 + height).
struct LocalBuffer {
  int u0 = 0;
  int v0 = 0;
  int width = 0;
  int height = 0;
  std::vector<double> energy;
  double& at(int u, int v) { return energy[static_cast<size_t>(v - v0) * width + (u - u0)]; }
  bool contains(int u, int v) const {
    return u >= u0 && u < u0 + width && v >= v0 && v < v0 + height;
  }
};

// Puts a cell's energy at its centroid, shared among the four nearest pixel centres with
// bilinear weights. The weights reproduce the centroid exactly (sum w_k x_k = x), so the
// image's energy centroid is that of the cells: no pixel-locking bias, unlike box
// coverage, whose bias no later blur can remove. For cells of <= 1 px the extra
// smoothing (a tent of one pixel) is below the screen's own blur. Returns what landed
// inside the buffer.
double splat(const Eigen::Vector2d& centroid, double energy, LocalBuffer* buffer);

// Separable blur in place; what the kernel carries past the buffer's edge is dropped (the
// buffer reaches past the trace by the kernel radius except where it stops at the image
// margin, beyond which nothing can blur back into the image).
void blur_buffer(const std::vector<double>& kernel, LocalBuffer* buffer);

}  // namespace facetlab::render
