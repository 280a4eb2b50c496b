#pragma once

// What `facetlab reconstruct` prints on stdout about a fit.

#include <string>

#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// Plain ASCII lines, each ending in '\n', for the CLI's stdout: the status ("status: ok" or
// "status: unreliable" with one indented line per reason); RMS CAD -> fitted (none when
// nothing matched) and the matched/unmatched counts; rounds, iterations, time and how many
// parameters the photos determined; with the cut model its values, and with the laser's tilt fitted
// every photo's tilt; the facet with the largest normal deviation and the one with the
// largest distance deviation (each with its sigma), or "no facet deviations".
std::string format_fit_summary(const ReconstructResult& result);

}  // namespace facetlab::inverse
