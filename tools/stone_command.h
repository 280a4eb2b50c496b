#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// facetlab stone make|show|convert|draw
void add_stone_command(CLI::App& app);

}  // namespace facetlab::cli
