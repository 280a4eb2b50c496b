#pragma once

// Points in an image bucketed on a uniform grid, so that the points near a pixel are found
// without scanning them all. The matcher asks for the detections within a window of every
// predicted trace several times per match, and the facet search asks whether each of a
// facet's beams lands on a free detection at every normal of its grid: on a brilliant,
// ~1000 predicted traces against ~800 detections, hundreds of thousands of times per fit.
// Both answers are exactly those of a scan of all points in index order.

#include <Eigen/Core>
#include <vector>

namespace facetlab::inverse {

class PixelGrid {
 public:
  // cell_px > 0: the side of a bucket; a query of radius r visits about (2 r / cell + 2)^2
  // buckets. Points with a coordinate that is not finite are never found. Over a very sparse
  // or very spread set, the cells grow so that there are at most a few per point.
  PixelGrid(std::vector<Eigen::Vector2d> points_px, double cell_px);

  // The indices of the points p with |p - centre|^2 <= radius^2, ascending.
  void within(const Eigen::Vector2d& centre_px, double radius_px, std::vector<int>* indices) const;

  // The point nearest to centre at a distance below radius_px (ties: the lowest index), or -1;
  // its distance in *distance_px.
  int nearest_below(const Eigen::Vector2d& centre_px, double radius_px, double* distance_px) const;

 private:
  struct CellRange {
    int x0, x1, y0, y1;  // inclusive; empty when x0 > x1 or y0 > y1
  };
  CellRange cells_around(const Eigen::Vector2d& centre_px, double radius_px) const;
  // Calls visit(j) for every point index j in the cells of the range.
  template <typename Visit>
  void for_each_in(const CellRange& range, Visit visit) const {
    for (int y = range.y0; y <= range.y1; ++y) {
      const int row = y * columns_;
      for (int k = first_[row + range.x0]; k < first_[row + range.x1 + 1]; ++k) visit(order_[k]);
    }
  }

  std::vector<Eigen::Vector2d> points_px_;
  Eigen::Vector2d low_px_ = Eigen::Vector2d::Zero();
  double cell_px_ = 1.0;
  int columns_ = 0, rows_ = 0;
  std::vector<int> first_;  // per cell (row-major), where its points start in order_; + end
  std::vector<int> order_;  // point indices by cell, ascending within each cell
};

}  // namespace facetlab::inverse
