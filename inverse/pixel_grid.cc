#include "inverse/pixel_grid.h"

#include <algorithm>
#include <cmath>

namespace facetlab::inverse {
namespace {

// At most this many cells per point (and at least kMinCells allowed): a few empty cells
// per query are cheap, millions to allocate are not.
constexpr double kCellsPerPoint = 4.0;
constexpr double kMinCells = 1024.0;
// Cell coordinates are widened by this fraction of a cell, so that rounding in
// (x - low) / cell never drops a point at the edge of a query's window.
constexpr double kEdgeSlack = 1e-9;

// The cell holding coordinate t (in cells from the grid's low corner), clamped to the grid;
// 0 for a t that is not a number.
int clamped_cell(double t, int count) {
  if (!(t >= 0.0)) return 0;
  if (t >= count - 1) return count - 1;
  return static_cast<int>(t);
}

}  // namespace

PixelGrid::PixelGrid(std::vector<Eigen::Vector2d> points_px, double cell_px)
    : points_px_(std::move(points_px)) {
  Eigen::Vector2d low = Eigen::Vector2d::Constant(INFINITY), high = -low;
  std::vector<int> finite;
  for (std::size_t j = 0; j < points_px_.size(); ++j) {
    if (!points_px_[j].allFinite()) continue;
    finite.push_back(static_cast<int>(j));
    low = low.cwiseMin(points_px_[j]);
    high = high.cwiseMax(points_px_[j]);
  }
  if (finite.empty()) return;  // no cells: nothing is ever found
  low_px_ = low;
  const Eigen::Vector2d extent = high - low;
  const double max_cells = std::max(kMinCells, kCellsPerPoint * static_cast<double>(finite.size()));
  cell_px_ = cell_px > 0 ? cell_px : 1.0;
  auto cells_along = [&](double length) { return std::floor(length / cell_px_) + 1.0; };
  if (!extent.allFinite()) {
    cell_px_ = INFINITY;  // spread beyond double range: one cell holds everything
  } else {
    while (cells_along(extent.x()) * cells_along(extent.y()) > max_cells) cell_px_ *= 2.0;
  }
  columns_ = std::isfinite(cell_px_) ? static_cast<int>(cells_along(extent.x())) : 1;
  rows_ = std::isfinite(cell_px_) ? static_cast<int>(cells_along(extent.y())) : 1;

  // Counting sort by cell; within a cell the points stay in index order.
  std::vector<int> cell_of(points_px_.size(), -1);
  first_.assign(static_cast<std::size_t>(columns_) * rows_ + 1, 0);
  for (int j : finite) {
    const Eigen::Vector2d t = (points_px_[j] - low_px_) / cell_px_;
    cell_of[j] = clamped_cell(t.y(), rows_) * columns_ + clamped_cell(t.x(), columns_);
    ++first_[cell_of[j] + 1];
  }
  for (std::size_t c = 1; c < first_.size(); ++c) first_[c] += first_[c - 1];
  order_.resize(finite.size());
  std::vector<int> next(first_.begin(), first_.end() - 1);
  for (int j : finite) order_[next[cell_of[j]]++] = j;
}

PixelGrid::CellRange PixelGrid::cells_around(const Eigen::Vector2d& centre_px,
                                             double radius_px) const {
  if (columns_ == 0) return {0, -1, 0, -1};
  const Eigen::Vector2d low = (centre_px.array() - radius_px - low_px_.array()) / cell_px_;
  const Eigen::Vector2d high = (centre_px.array() + radius_px - low_px_.array()) / cell_px_;
  return {clamped_cell(low.x() - kEdgeSlack, columns_),
          clamped_cell(high.x() + kEdgeSlack, columns_), clamped_cell(low.y() - kEdgeSlack, rows_),
          clamped_cell(high.y() + kEdgeSlack, rows_)};
}

void PixelGrid::within(const Eigen::Vector2d& centre_px, double radius_px,
                       std::vector<int>* indices) const {
  indices->clear();
  const double radius2 = radius_px * radius_px;
  for_each_in(cells_around(centre_px, radius_px), [&](int j) {
    if ((points_px_[j] - centre_px).squaredNorm() <= radius2) indices->push_back(j);
  });
  std::sort(indices->begin(), indices->end());
}

int PixelGrid::nearest_below(const Eigen::Vector2d& centre_px, double radius_px,
                             double* distance_px) const {
  int best = -1;
  double best_px = radius_px;
  for_each_in(cells_around(centre_px, radius_px), [&](int j) {
    const double d = (points_px_[j] - centre_px).norm();
    if (d < best_px || (d == best_px && best >= 0 && j < best)) best_px = d, best = j;
  });
  if (distance_px != nullptr) *distance_px = best_px;
  return best;
}

}  // namespace facetlab::inverse
