// PixelGrid against the scan it replaces: every point in index order, the same distance
// expressions, on crowded, spread, degenerate and non-finite point sets.

#include "inverse/pixel_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace facetlab::inverse {
namespace {

std::vector<int> scan_within(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& c,
                             double radius) {
  std::vector<int> out;
  for (std::size_t j = 0; j < points.size(); ++j)
    if (points[j].allFinite() && (points[j] - c).squaredNorm() <= radius * radius)
      out.push_back(static_cast<int>(j));
  return out;
}

int scan_nearest_below(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& c,
                       double radius, double* distance) {
  int best = -1;
  double best_px = radius;
  for (std::size_t j = 0; j < points.size(); ++j) {
    const double d = (points[j] - c).norm();
    if (points[j].allFinite() && d < best_px) best_px = d, best = static_cast<int>(j);
  }
  *distance = best_px;
  return best;
}

void expect_as_scan(const std::vector<Eigen::Vector2d>& points, double cell_px,
                    const std::vector<Eigen::Vector2d>& centres, const std::vector<double>& radii) {
  const PixelGrid grid(points, cell_px);
  std::vector<int> found;
  for (const Eigen::Vector2d& c : centres) {
    for (double r : radii) {
      SCOPED_TRACE(::testing::Message() << "centre " << c.transpose() << " radius " << r);
      grid.within(c, r, &found);
      EXPECT_EQ(found, scan_within(points, c, r));
      double grid_px = -1, scan_px = -1;
      EXPECT_EQ(grid.nearest_below(c, r, &grid_px), scan_nearest_below(points, c, r, &scan_px));
      EXPECT_EQ(grid_px, scan_px);
    }
  }
}

// Detections of a brilliant's photo: ~800 in a disc, crowded at the centre, some exactly
// coincident (a spurious copy of a trace), queried at random pixels, at points of the set
// and exactly one radius away from them (the boundary is inclusive for within, exclusive
// for nearest_below), with the radii the matcher and the facet search use.
TEST(PixelGrid, FindsWhatAScanFindsOnACrowdedImage) {
  std::mt19937 rng(4);
  std::normal_distribution<double> gauss(0.0, 250.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector2d> points;
  for (int k = 0; k < 800; ++k) points.emplace_back(1000 + gauss(rng), 1000 + gauss(rng));
  points.push_back(points[17]);
  points.push_back(points[400]);
  std::vector<Eigen::Vector2d> centres;
  for (int k = 0; k < 300; ++k) centres.emplace_back(2000 * unit(rng), 2000 * unit(rng));
  for (int k = 0; k < 100; ++k) centres.push_back(points[k]);
  for (int k = 0; k < 50; ++k) centres.push_back(points[k] + Eigen::Vector2d(3.0, 0.0));
  for (double cell : {0.5, 3.0, 8.0, 100.0})
    expect_as_scan(points, cell, centres, {0.0, 1.0, 3.0, 12.5, 50.0, 1e4});
}

TEST(PixelGrid, DegenerateAndNonFiniteSets) {
  const std::vector<Eigen::Vector2d> centres = {{0, 0}, {5, 5}, {-1e3, 2e3}, {1e300, -1e300}};
  const std::vector<double> radii = {0.0, 1.0, 7.0, 1e301, INFINITY};
  expect_as_scan({}, 4.0, centres, radii);
  expect_as_scan({{5, 5}}, 4.0, centres, radii);
  expect_as_scan({{5, 5}, {5, 5}, {5, 5}}, 4.0, centres, radii);
  // All on one line, and spread wider than any grid could hold.
  std::vector<Eigen::Vector2d> line;
  for (int k = 0; k < 200; ++k) line.emplace_back(0.37 * k, 2.0);
  expect_as_scan(line, 1.0, centres, radii);
  expect_as_scan({{-1e300, 0}, {1e300, 0}, {0, 1e300}, {0, 0}}, 4.0, centres, radii);
  expect_as_scan({{-1.7e308, -1.7e308}, {1.7e308, 1.7e308}, {1, 1}}, 4.0, centres, radii);
  // Points that are not finite are never found.
  expect_as_scan({{NAN, 0}, {3, 4}, {INFINITY, 1}, {0, -INFINITY}}, 4.0, centres, radii);
}

}  // namespace
}  // namespace facetlab::inverse
