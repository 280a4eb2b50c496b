#include "tools/cli.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "tools/batch_command.h"
#include "tools/calibrate_command.h"
#include "tools/compare_command.h"
#include "tools/detect_command.h"
#include "tools/reconstruct_command.h"
#include "tools/render_command.h"
#include "tools/stone_command.h"
#include "tools/trace_command.h"
#include "util/error.h"

namespace facetlab::cli {

int run(int argc, char** argv) {
  CLI::App app{
      "facetlab: reconstruct the shape of a cut stone from the light it throws on a screen.\n"
      "Run 'facetlab COMMAND --help' for the options of a command."};
  app.set_version_flag("--version", std::string("facetlab ") + FACETLAB_VERSION);
  app.require_subcommand(1);
  add_stone_command(app);
  add_trace_command(app);
  add_render_command(app);
  add_detect_command(app);
  add_calibrate_command(app);
  add_reconstruct_command(app);
  add_batch_command(app);
  add_compare_command(app);
  try {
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
