#pragma once

// The fit's knobs as CLI options, shared by `facetlab reconstruct` and `facetlab batch`.

#include "inverse/reconstruct.h"
#include "tools/cli_fwd.h"
#include "tools/reconstruct_job.h"

namespace facetlab::cli {

// The fit's options, each checked against its meaning when parsed, and the detection options
// (tools/detection_options.h).
void add_fit_options(CLI::App* command, inverse::ReconstructOptions* options,
                     DetectionSettings* detection);

}  // namespace facetlab::cli
