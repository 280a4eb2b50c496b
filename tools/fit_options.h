#pragma once

// The fit's knobs as CLI options, shared by `facetlab reconstruct` and `facetlab batch`.

#include "inverse/reconstruct.h"
#include "tools/cli_fwd.h"
#include "tools/reconstruct_job.h"

namespace facetlab::cli {

void add_fit_options(CLI::App* command, inverse::ReconstructOptions* options,
                     DetectionSettings* detection);

// Throws InputError for values outside their range.
void check_fit_options(const inverse::ReconstructOptions& options,
                       const DetectionSettings& detection);

}  // namespace facetlab::cli
