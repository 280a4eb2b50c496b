#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab compare FITTED REFERENCE [--reference-rig R]: facet by facet, in the rig frame.
void add_compare_command(CLI::App& app);

}  // namespace facetlab::cli
