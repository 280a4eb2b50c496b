#pragma once

// Numbers in the calibration's messages.

#include <cstdio>
#include <string>

namespace facetlab::calib {

// `value` with `digits` decimals.
inline std::string fixed_text(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

}  // namespace facetlab::calib
