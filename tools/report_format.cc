#include "tools/report_format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "util/markup_text.h"

namespace facetlab::inverse::report {

std::string escaped(const std::string& text) {
  return markup_escaped(text, Markup::kHtml);
}

std::string plain(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    const unsigned char byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte > 0x7E) c = '?';
  }
  return out;
}

std::string fixed(double value, int decimals) {
  if (!std::isfinite(value)) return kNoNumber;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string text = buffer;
  // "-0.000" says nothing "0.000" does not.
  if (text.find_first_not_of("-0.") == std::string::npos && text[0] == '-') text.erase(0, 1);
  return text;
}

int decimals_for_sigma(double sigma, int fallback) {
  if (!std::isfinite(sigma) || sigma <= 0.0) return fallback;
  // The 1e-9 keeps exact powers of ten (0.001) from landing a digit lower through rounding.
  return std::clamp(1 - static_cast<int>(std::floor(std::log10(sigma) + 1e-9)), 0, 10);
}

std::string with_sigma(double value, double sigma, int minimum_decimals, const char* separator) {
  const int decimals = std::max(minimum_decimals, decimals_for_sigma(sigma, minimum_decimals));
  return fixed(value, decimals) + separator + fixed(sigma, decimals);
}

bool beyond_3_sigma(double deviation, double sigma) {
  return std::isfinite(deviation) && std::isfinite(sigma) && sigma > 0.0 &&
         std::abs(deviation) > 3.0 * sigma;
}

std::string cad_difference_html(int differing_facets, int facets) {
  const std::string count = std::to_string(differing_facets) + " of " + std::to_string(facets);
  if (differing_facets == 0) {
    return count +
           " facets differ from the CAD beyond 3\u03c3: the stone matches its design within "
           "the fit's uncertainty";
  }
  return count +
         " facets differ from the CAD beyond 3\u03c3: the stone as cut differs measurably from "
         "its design (usual for a real stone; the fit itself is judged by its residuals). The "
         "deviation table below lists by how much.";
}

}  // namespace facetlab::inverse::report
