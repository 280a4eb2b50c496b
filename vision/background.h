#pragma once

// Linearisation of a photograph and its background (screen glow, ambient light,
// vignetting) and noise, the first steps of trace detection (thesis ch. 4.4, 8.1: the traces
// sit on a screen that is never black).
//
// Images: pixel (u, v) is column u, row v; the centre of the top-left pixel is (0, 0).
// Linear values are in data numbers (DN) of the linearised scale: a linear camera's raw
// values, or the response curve's output for a gamma-encoded photo.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace facetlab::vision {

// How stored codes become values proportional to light. gamma = 1 and no curve: the codes
// are linear already (raw 16-bit). gamma = 2.2: an sRGB-like 8-bit photo, linear =
// full_scale * (code / full_scale)^gamma. A response curve (one linear value per code,
// increasing; 256 or 65536 entries) replaces the gamma.
struct Linearisation {
  double gamma = 1.0;
  std::vector<double> response_curve;
  // Stored code at which the sensor clips (a 12-bit camera in a 16-bit file: 4095); 0 means
  // the top code of the depth.
  double saturation_code = 0.0;
};

struct LinearImage {
  cv::Mat values;               // CV_32F, linear DN
  cv::Mat saturated;            // CV_8U, 255 where the stored code is at/near the top
  double saturation_level = 0;  // linear value of the top code
  int bit_depth = 0;            // 8 or 16 (of the stored image)
  // Linear value of each stored code (256 or 65536 entries): the size of a code step,
  // whose rounding is noise of its own (quantisation_variance).
  std::vector<float> code_values;
};

// Variance the rounding to whole codes adds at linear level `level`: step^2 / 12 for the
// step between the codes around it (1/12 DN^2 for a linear camera). A background whose
// noise is below a step reads one or two codes, and its measured scatter then says
// little of how far a code may stray; the detector adds this to the measured noise.
double quantisation_variance(const LinearImage& image, double level);

// Fraction of the top code from which a stored code counts as saturated: cameras clip a
// little below the top and their response bends before it.
inline constexpr double kSaturationFraction = 0.98;

// 8- or 16-bit, 1, 3 or 4 channels (colour is averaged: the traces are a laser's colour,
// and every channel adds photons). Throws InputError naming `source` for other depths or
// a bad linearisation.
LinearImage linearise(const cv::Mat& image, const Linearisation& linearisation,
                      const std::string& source);

// Stored code -> linear value and back, for one code (tests, and the overlay).
double linear_from_code(double code, double full_scale_code, const Linearisation& linearisation);
double code_from_linear(double linear, double full_scale_code, const Linearisation& linearisation);

struct BackgroundOptions {
  int cell_px = 64;         // grid cell: larger than a trace, smaller than the glow's scale
  double clip_sigma = 3.0;  // sigma clipping of each cell's samples
  int clip_iterations = 3;
  int max_samples_per_cell = 1024;   // cells are subsampled on a regular lattice for speed
  double min_valid_fraction = 0.25;  // a cell with fewer valid samples borrows neighbours
  // Smallest noise reported (linear DN): a noiseless synthetic or heavily quantised image
  // must not divide by zero downstream.
  double noise_floor = 0.05;
};

// The smooth background and the noise of the background alone (read noise plus the
// photon noise of the glow), kept at grid resolution and interpolated on demand: two
// full-resolution float maps of a 12-Mpx photo would be 96 MB written and read once.
struct Background {
  cv::Mat level_grid;  // CV_32F: the cell values the maps interpolate (rows x cols of cells)
  cv::Mat noise_grid;
  int cell_px = 64;
  cv::Size image_size;
  double median_level = 0;
  double median_noise = 0;
  // Per image column / row: the lower grid cell of the bilinear interpolation and the
  // weight of the upper one (linear extrapolation beyond the outer cell centres).
  std::vector<int> column_cell, row_cell;
  std::vector<float> column_weight, row_weight;
};

// The interpolated level / noise at pixel (x, y) (inside the image).
float level_at(const Background& background, int x, int y);
float noise_at(const Background& background, int x, int y);
// One image row of the level / noise (image_size.width values).
void level_row(const Background& background, int y, float* out);
void noise_row(const Background& background, int y, float* out);
// The upper median of a CV_32F grid (level_grid, noise_grid); 0 for an empty grid.
double grid_median(const cv::Mat& grid);
// Full-resolution maps (CV_32F), for tests and inspection.
cv::Mat level_map(const Background& background);
cv::Mat noise_map(const Background& background);

// Robust background: per cell, the pixels not excluded (non-zero = excluded: traces,
// saturated pixels, the laser hole, the caller's mask) are sigma-clipped around their
// median with a MAD scale (1.4826 x the median absolute deviation); the level is the
// clipped mean and the noise the clipped standard deviation corrected for the clipping
// (a median and a MAD of integer codes would be quantised). Cells that stand out from
// their 3x3 neighbourhood (a trace too large to mask) take its median; the grid is then
// interpolated bilinearly between cell centres (extrapolated linearly at the borders).
// Only the sampling lattice of each cell is read.
Background estimate_background(const cv::Mat& values, const cv::Mat& excluded,
                               const BackgroundOptions& options);

}  // namespace facetlab::vision
