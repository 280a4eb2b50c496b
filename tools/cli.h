#pragma once

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// Adds every facetlab command to `app` (the tests walk them for their help texts).
void add_commands(CLI::App& app);

// Runs the facetlab command line. Returns the process exit code: 0 success, 2 bad input or
// usage (one line on stderr naming the file and the problem), 1 anything else.
int run(int argc, char** argv);

}  // namespace facetlab::cli
