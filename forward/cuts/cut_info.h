#pragma once

#include <string>
#include <vector>

namespace facetlab::forward {

// The values a cut parameter may take. Counts (a number of sides) must also be whole.
struct ValueRange {
  double low = 0.0;
  double high = 0.0;
  bool low_closed = false;   // low itself allowed
  bool high_closed = false;  // high itself allowed
  bool whole_number = false;

  bool contains(double value) const;
  std::string describe() const;  // "(0, 90)", "[0, 100]", "a whole number in [3, 1024]"
};

// One parameter of a cut, in industry units: angles in degrees, tiers in per cent of the
// girdle diameter (or of the side, for square cuts), lengths in mm, counts.
struct CutParameterInfo {
  std::string name;  // ends in _deg, _pct, _mm, or is a count
  double default_value = 0.0;
  std::string unit;     // "deg", "%", "mm", "count"
  std::string meaning;  // one sentence, with the exact definition
  ValueRange range;
};

// Shorthands for the ranges the catalogue uses.
ValueRange open_range(double low, double high);         // (low, high)
ValueRange closed_range(double low, double high);       // [low, high]
ValueRange low_closed_range(double low, double high);   // [low, high)
ValueRange high_closed_range(double low, double high);  // (low, high]
ValueRange count_range(double low, double high);        // whole numbers in [low, high]

// The angle in degrees between a tier of facets and the girdle plane: in (0, 90).
CutParameterInfo tilt_parameter(const std::string& name, double default_deg,
                                const std::string& meaning);

// "95", "0.5", "1e-07": a parameter value as the user would type it.
std::string format_parameter_value(double value);

struct CutInfo {
  std::string type;  // "chaton", "round_brilliant", ...
  std::string description;
  std::vector<CutParameterInfo> parameters;
};

}  // namespace facetlab::forward
