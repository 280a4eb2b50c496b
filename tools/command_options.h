#pragma once

// The conventions every facetlab command follows (docs/cli.md, "Conventions"): numeric
// options checked against their meaning when parsed, --quiet / --verbose / --json, the
// summary on stdout, and output files whose folder is checked before any work starts.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace facetlab::cli {

// Checks for numeric options, attached with `->check(...)`: a value outside is a usage
// error (exit 2) naming the option, before the command runs. "nan" and "inf" are refused
// by all of them.
CLI::Validator finite_number();
CLI::Validator positive_number();                            // > 0
CLI::Validator non_negative_number();                        // >= 0
CLI::Validator number_between(double low, double high);      // low <= value <= high
CLI::Validator number_above_up_to(double low, double high);  // low < value <= high
CLI::Validator whole_number_between(long long low, long long high);

// --girdle-diameter-mm D (default 10, > 0), for every command that may read a GemCad .asc
// design, whose distances are relative.
void add_girdle_diameter_option(CLI::App* command, double* girdle_diameter_mm);

struct OutputStyle {
  bool quiet = false;    // nothing on stderr but errors and warnings (the summary stays)
  bool verbose = false;  // also the inputs read (with their SHA-256) and step times
  bool json = false;     // the summary as one JSON document on stdout
};

// Adds --quiet and --verbose (which exclude each other) and, for a command that prints a
// summary, --json.
void add_output_flags(CLI::App* command, OutputStyle* style, bool with_json = true);

// A progress line on stderr (not with --quiet); a detail line only with --verbose.
void progress(const OutputStyle& style, const std::string& line);
void detail(const OutputStyle& style, const std::string& line);
// A warning on stderr, also with --quiet.
void warn(const std::string& line);
// The summary on stdout: `json` with --json, else `text`.
void print_summary(const OutputStyle& style, const std::string& text, const nlohmann::json& json);

// Refuses, as bad input naming `option`, an output path whose folder does not exist or is
// not a folder, or which is itself a folder. An empty path (option not given) passes.
void check_output_file(const std::string& option, const std::string& path);

}  // namespace facetlab::cli
