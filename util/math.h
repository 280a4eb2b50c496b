#pragma once

// Small numerical helpers used across the folders: pi and angle units, medians.

#include <algorithm>
#include <cstddef>
#include <vector>

namespace facetlab {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kDegPerRad = 180.0 / kPi;

// The element at index size/2 of the sorted values (for an even count the upper of the two
// middle ones), found in O(n) by partially reordering `values`. `values` must not be empty.
template <typename T>
T upper_median_in_place(std::vector<T>& values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The median: the middle value, or the mean of the two middle values for an even count.
// `values` must not be empty.
inline double median(std::vector<double> values) {
  const std::size_t mid = values.size() / 2;
  const double upper = upper_median_in_place(values);
  if (values.size() % 2 == 1) return upper;
  // After nth_element the lower middle value is the largest of the elements before `mid`.
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + mid));
}

}  // namespace facetlab
