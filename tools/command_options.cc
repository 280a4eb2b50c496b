#include "tools/command_options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "util/error.h"
#include "util/json_access.h"

namespace facetlab::cli {
namespace {

// The whole text as a double, or nullopt-like false when it is not one number.
bool parse_number(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return *end == '\0';
}

std::string value_text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// A validator from a predicate on finite numbers and the phrase that says what it wants.
CLI::Validator numeric(std::function<bool(double)> accepts, const std::string& wanted) {
  return CLI::Validator(
      [accepts, wanted](std::string& text) -> std::string {
        double value = 0;
        if (!parse_number(text, &value)) return "'" + text + "' is not a number";
        if (!std::isfinite(value) || !accepts(value)) return "must be " + wanted + ", not " + text;
        return "";
      },
      "");
}

}  // namespace

CLI::Validator finite_number() {
  return numeric([](double) { return true; }, "a finite number");
}

CLI::Validator positive_number() {
  return numeric([](double v) { return v > 0; }, "a finite number > 0");
}

CLI::Validator non_negative_number() {
  return numeric([](double v) { return v >= 0; }, "a finite number >= 0");
}

CLI::Validator number_between(double low, double high) {
  return numeric([low, high](double v) { return v >= low && v <= high; },
                 "a number in [" + value_text(low) + ", " + value_text(high) + "]");
}

CLI::Validator number_above_up_to(double low, double high) {
  return numeric([low, high](double v) { return v > low && v <= high; },
                 "a number in (" + value_text(low) + ", " + value_text(high) + "]");
}

CLI::Validator whole_number_between(long long low, long long high) {
  return CLI::Validator(
      [low, high](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long value = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || *end != '\0' || errno == ERANGE)
          return "'" + text + "' is not a whole number";
        if (value < low || value > high)
          return "must be a whole number in [" + std::to_string(low) + ", " + std::to_string(high) +
                 "], not " + text;
        return "";
      },
      "");
}

void add_girdle_diameter_option(CLI::App* command, double* girdle_diameter_mm) {
  command
      ->add_option("--girdle-diameter-mm", *girdle_diameter_mm,
                   "Real girdle diameter of a GemCad .asc design, mm")
      ->capture_default_str()
      ->check(positive_number());
}

void add_output_flags(CLI::App* command, OutputStyle* style, bool with_json) {
  CLI::Option* quiet = command->add_flag("--quiet", style->quiet,
                                         "No progress lines on stderr, only errors and warnings");
  CLI::Option* verbose = command->add_flag(
      "--verbose", style->verbose, "Also the inputs read (with their SHA-256) and step times");
  quiet->excludes(verbose);
  if (with_json) command->add_flag("--json", style->json, "Print the summary as JSON on stdout");
}

void progress(const OutputStyle& style, const std::string& line) {
  if (!style.quiet) std::cerr << line << "\n" << std::flush;
}

void detail(const OutputStyle& style, const std::string& line) {
  if (style.verbose) std::cerr << line << "\n" << std::flush;
}

void warn(const std::string& line) {
  std::cerr << "warning: " << line << "\n" << std::flush;
}

void print_summary(const OutputStyle& style, const std::string& text, const nlohmann::json& json) {
  std::cout << (style.json ? dump_json(json) : text) << std::flush;
}

void check_output_file(const std::string& option, const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty()) return;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(located(path, "", option + " names a folder, not a file"));
  const fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) return;  // the current folder
  if (!fs::exists(folder, ec))
    throw InputError(
        located(path, "", "the folder " + folder.string() + " does not exist (" + option + ")"));
  if (!fs::is_directory(folder, ec))
    throw InputError(located(path, "", folder.string() + " is not a folder (" + option + ")"));
}

}  // namespace facetlab::cli
