#include "tools/cli.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>

#include "tools/batch_command.h"
#include "tools/calibrate_command.h"
#include "tools/command_provenance.h"
#include "tools/compare_command.h"
#include "tools/detect_command.h"
#include "tools/reconstruct_command.h"
#include "tools/render_command.h"
#include "tools/stone_command.h"
#include "tools/trace_command.h"
#include "util/error.h"

namespace facetlab::cli {
namespace {

std::string command_names(const CLI::App& group) {
  std::string names;
  for (const CLI::App* sub : group.get_subcommands({}))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

// A command group (facetlab itself, `stone`, ...) names its subcommand in the next word.
// Checked before CLI11 parses, so that a misspelt or missing command is named as such
// instead of as a stray argument, and `facetlab bogus --help` is not the top-level help.
void check_command_words(const CLI::App& app, int argc, char** argv) {
  const CLI::App* group = &app;
  std::string path;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (group->get_subcommands({}).empty()) return;
    if (!word.empty() && word[0] == '-') {
      if (word == "--help" || word == "-h" || word == "--version") return;
      throw CLI::ParseError(path + (path.empty() ? "" : " ") + word +
                                ": expected a command first (" + command_names(*group) + ")",
                            CLI::ExitCodes::ExtrasError);
    }
    const CLI::App* next = nullptr;
    for (const CLI::App* sub : group->get_subcommands({}))
      if (sub->check_name(word)) next = sub;
    if (next == nullptr)
      throw CLI::ParseError("unknown command '" + (path.empty() ? "" : path + " ") + word +
                                "' (commands: " + command_names(*group) + ")",
                            CLI::ExitCodes::ExtrasError);
    path += (path.empty() ? "" : " ") + word;
    group = next;
  }
  if (!group->get_subcommands({}).empty())
    throw CLI::ParseError(
        (path.empty() ? std::string("missing command") : "missing command after '" + path + "'") +
            " (commands: " + command_names(*group) + ")",
        CLI::ExitCodes::RequiredError);
}

}  // namespace

void add_commands(CLI::App& app) {
  add_stone_command(app);
  add_trace_command(app);
  add_render_command(app);
  add_detect_command(app);
  add_calibrate_command(app);
  add_reconstruct_command(app);
  add_batch_command(app);
  add_compare_command(app);
}

int run(int argc, char** argv) {
  CLI::App app{
      "facetlab: reconstruct the shape of a cut stone from the light it throws on a screen.\n"
      "Run 'facetlab COMMAND --help' for the options of a command."};
  app.set_version_flag("--version", std::string("facetlab ") + FACETLAB_VERSION);
  app.require_subcommand(1);
  add_commands(app);
  remember_command_line(argc, argv);
  // Forgotten when this run ends, so that a later in-process parse quotes its own.
  struct Forget {
    ~Forget() { remember_command_line(0, nullptr); }
  } forget;
  try {
    check_command_words(app, argc, argv);
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "facetlab: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "facetlab: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace facetlab::cli
