#pragma once

// The provenance of what a command writes (util/provenance.h), built from its parsed options:
// the command line, the options in force and the input files.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tools/cli_fwd.h"

namespace facetlab::cli {

// Kept by cli::run while it runs, so that provenance quotes the command line as typed
// (argc 0 forgets it).
void remember_command_line(int argc, char** argv);

// Every option of `command` (a parsed subcommand) with the value in force: as given, else
// its default; flags as true/false; numbers as numbers. Options without a value are null.
nlohmann::json options_in_force(const CLI::App& command);

// The provenance object for an output of `command` read from `inputs`; with --verbose each
// input and its hash is also listed on stderr.
nlohmann::json command_provenance(const CLI::App& command, const std::vector<std::string>& inputs);

}  // namespace facetlab::cli
