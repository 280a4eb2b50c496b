#pragma once

// Text and numbers as the report and the fit summary print them.

#include <string>

namespace facetlab::inverse::report {

// En dash, for values that are not finite.
inline constexpr const char* kNoNumber = "\u2013";

// Text for element content or a double-quoted attribute (util/markup_text.h).
std::string escaped(const std::string& text);

// For stdout: printable ASCII stays, everything else (a newline in a facet name would break
// the line structure) becomes '?'.
std::string plain(const std::string& text);

// `value` with `decimals` decimals; kNoNumber when it is not finite; never "-0.000".
std::string fixed(double value, int decimals);

// Decimals that show a standard deviation with two significant digits (0.0123 -> 0.012),
// and so the value it belongs to to the same place; `fallback` when sigma gives no scale.
int decimals_for_sigma(double sigma, int fallback);

// "value<separator>sigma", both to the place decimals_for_sigma gives, at least
// `minimum_decimals`.
std::string with_sigma(double value, double sigma, int minimum_decimals, const char* separator);

// A deviation is significant when it exceeds 3 sigma; with no usable sigma it cannot be.
bool beyond_3_sigma(double deviation, double sigma);

// The summary's line on facets beyond 3 sigma, worded as what it means: how many facets of
// the measured stone differ measurably from the CAD design (a real stone usually does), not
// a failure of the fit. HTML (escaped text).
std::string cad_difference_html(int differing_facets, int facets);

}  // namespace facetlab::inverse::report
