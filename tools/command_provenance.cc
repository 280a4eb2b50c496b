#include "tools/command_provenance.h"

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>

#include "util/provenance.h"

namespace facetlab::cli {
namespace {

std::string& remembered_command_line() {
  static std::string line;
  return line;
}

// A word as a POSIX shell reads it back: quoted when it holds anything but safe characters.
std::string shell_word(const std::string& word) {
  const bool safe = !word.empty() && word.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=:+,@%") == std::string::npos;
  if (safe) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

nlohmann::json value_of(const std::string& text) {
  if (text.empty()) return nullptr;
  char* end = nullptr;
  const double number = std::strtod(text.c_str(), &end);
  if (*end == '\0') return number;
  return text;
}

// "facetlab stone make" for the `make` subcommand of `stone`.
std::string command_path(const CLI::App& command) {
  std::string path;
  for (const CLI::App* app = &command; app != nullptr; app = app->get_parent())
    path = (app->get_parent() == nullptr ? std::string("facetlab") : app->get_name()) +
           (path.empty() ? "" : " " + path);
  return path;
}

// The command line rebuilt from the parse, for runs that did not come through cli::run.
std::string rebuilt_command_line(const CLI::App& command) {
  std::string line = command_path(command);
  for (const CLI::Option* option : command.get_options()) {
    if (option->count() == 0 || option == command.get_help_ptr()) continue;
    const bool positional = option->nonpositional() == false;
    if (!positional) line += " " + option->get_name();
    for (const std::string& value : option->results()) line += " " + shell_word(value);
  }
  return line;
}

}  // namespace

void remember_command_line(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i)
    line += (i == 0 ? std::string("facetlab") : " " + shell_word(argv[i]));
  remembered_command_line() = line;
}

nlohmann::json options_in_force(const CLI::App& command) {
  nlohmann::json options = nlohmann::json::object();
  for (const CLI::Option* option : command.get_options()) {
    if (option == command.get_help_ptr()) continue;
    const std::string name = option->get_name();
    if (option->get_type_size() == 0) {  // a flag
      options[name] = option->count() > 0;
      continue;
    }
    const std::vector<std::string> given = option->results();
    if (given.empty()) {
      options[name] = value_of(option->get_default_str());
    } else if (given.size() == 1 && option->get_items_expected_max() <= 1) {
      options[name] = value_of(given[0]);
    } else {
      nlohmann::json values = nlohmann::json::array();
      for (const std::string& v : given) values.push_back(value_of(v));
      options[name] = values;
    }
  }
  return options;
}

nlohmann::json command_provenance(const CLI::App& command, const std::vector<std::string>& inputs) {
  Provenance p;
  p.command =
      remembered_command_line().empty() ? rebuilt_command_line(command) : remembered_command_line();
  p.input_paths = inputs;
  p.options = options_in_force(command);
  nlohmann::json provenance = provenance_json(p);
  // --verbose (tools/command_options.h) lists what was read.
  const CLI::Option* verbose = command.get_option_no_throw("--verbose");
  if (verbose != nullptr && verbose->count() > 0) {
    for (const nlohmann::json& input : provenance["inputs"])
      std::cerr << "input " << input["path"].get<std::string>() << " sha256 "
                << input["sha256"].get<std::string>() << "\n";
  }
  return provenance;
}

}  // namespace facetlab::cli
