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

// The discrete analogue of a Gaussian of variance sigma_px^2 (T(n) = exp(-t) I_n(t), t =
// sigma^2; Lindeberg 1990): exactly that variance for any sigma, and the identity at 0. It
// blurs an image whose pixels already integrate the light over their area (the sharp
// path, area_splat), where the pixel-integrated kernel would add the pixel's box twice.
std::vector<double> discrete_gaussian_kernel(double sigma_px);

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

// Puts a cell's energy into the pixels its image triangle covers, in proportion to the
// area each pixel's square [u - 1/2, u + 1/2] x [v - 1/2, v + 1/2] holds of it: the exact
// pixel-area integration of a uniform triangle (sharp focus). Returns what landed inside
// the buffer; *moment_error_px (when given) gains landed x (cell centroid - the landed
// energy's centroid), what the pixel grid moves the trace's first moment (pixel locking).
double area_splat(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                  double energy, LocalBuffer* buffer, Eigen::Vector2d* moment_error_px);

// Separable blur in place; what the kernel carries past the buffer's edge is dropped (the
// buffer reaches past the trace by the kernel radius except where it stops at the image
// margin, beyond which nothing can blur back into the image).
void blur_buffer(const std::vector<double>& kernel, LocalBuffer* buffer);

}  // namespace facetlab::render
