#include "forward/cuts/cut_info.h"

#include <cmath>
#include <cstdio>

namespace facetlab::forward {

bool ValueRange::contains(double value) const {
  if (!std::isfinite(value)) return false;
  if (whole_number && value != std::floor(value)) return false;
  const bool above_low = low_closed ? value >= low : value > low;
  const bool below_high = high_closed ? value <= high : value < high;
  return above_low && below_high;
}

std::string ValueRange::describe() const {
  const std::string interval = std::string(low_closed ? "[" : "(") + format_parameter_value(low) +
                               ", " + format_parameter_value(high) + (high_closed ? "]" : ")");
  return whole_number ? "a whole number in " + interval : interval;
}

ValueRange open_range(double low, double high) {
  return {low, high, false, false, false};
}
ValueRange closed_range(double low, double high) {
  return {low, high, true, true, false};
}
ValueRange low_closed_range(double low, double high) {
  return {low, high, true, false, false};
}
ValueRange high_closed_range(double low, double high) {
  return {low, high, false, true, false};
}
ValueRange count_range(double low, double high) {
  return {low, high, true, true, true};
}

CutParameterInfo tilt_parameter(const std::string& name, double default_deg,
                                const std::string& meaning) {
  return {name, default_deg, "deg", meaning, open_range(0.0, 90.0)};
}

std::string format_parameter_value(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

}  // namespace facetlab::forward
